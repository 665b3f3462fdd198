"""A planned speed above the robot's maximum: checks say so, and estimate and simulator agree.

The robot drives at most ``maximum_speed_mps`` (2 m/s): a waypoint's 5 m/s made the estimate
drop while the simulator took far longer, and every check said nothing. File imports already
clamp such speeds with a note; a plan made in the editor now gets the same words.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from cli_run import weed
from simkit import mission, route

from weed_core.mission.checks import check_mission
from weed_core.mission.estimate import estimate_mission
from weed_core.mission.model import Mission
from weed_core.sim.runner import run


def _straight(speed: float | str, wp_speed: float | None = None) -> Mission:
    r = route("p", [(0, 0), (100, 0), (300, 0)])
    r["speed"] = speed
    if wp_speed is not None:
        r["waypoints"][1]["speed_mps"] = wp_speed
    return mission([r], settings={"perfect_sensing": True})


def test_checks_name_each_speed_above_the_maximum_where_it_is_set() -> None:
    warned = [w for w in check_mission(_straight(4.0, 5.0)) if w.code == "speed_above_max"]
    assert [(w.item, w.field, w.waypoint) for w in warned] == [
        ("route 'p'", "speed", None),
        ("route 'p' waypoint 2", "speed_mps", 1),
    ]
    assert "speed 5 m/s is above the robot's 2 m/s maximum; it drives 2 m/s" in warned[1].message
    assert warned[1].severity == "warning"
    assert not [w for w in check_mission(_straight("maximum", 2.0)) if w.code == "speed_above_max"]


def test_the_estimate_and_the_simulator_drive_a_too_fast_plan_at_the_maximum() -> None:
    fast, top = _straight(4.0, 5.0), _straight("maximum", 2.0)
    assert estimate_mission(fast).total_time_s == pytest.approx(estimate_mission(top).total_time_s)
    t_fast = run(fast, seed=1).summary["sim_time_s"]
    t_top = run(top, seed=1).summary["sim_time_s"]
    assert t_fast == pytest.approx(t_top, abs=0.5)
    # ... and the estimate is what the simulator takes, not the 5 m/s it was asked for.
    assert estimate_mission(fast).total_time_s == pytest.approx(t_fast, rel=0.03)


def test_weed_validate_and_info_say_the_robot_drives_its_maximum(tmp_path: Path) -> None:
    path = tmp_path / "fast.mission.json"
    path.write_text(_straight("conservative", 5.0).model_dump_json())
    out = weed("validate", str(path))
    assert out.returncode == 0, out.stderr
    assert (
        f"{path}: route 'p' waypoint 2: speed_mps: speed 5 m/s is above the robot's 2 m/s maximum"
        in out.stdout
    ), out.stdout
    info = json.loads(weed("info", str(path), "--json").stdout)
    assert any(w["code"] == "speed_above_max" for w in info["warnings"])
    top = estimate_mission(_straight("conservative", 2.0)).total_time_s
    assert info["estimated_time_s"] == pytest.approx(top, rel=1e-6)
