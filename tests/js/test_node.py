"""The browser's pure modules under Node: their unit tests (``node --test tests/js``), and the
editor's quick estimate against the planner's for the same mission and robot numbers."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path
from typing import Any

import pytest

from weed_core.mission import Mission
from weed_core.mission.estimate import estimate_mission
from weed_core.robot.config import RobotConfig

REPO = Path(__file__).resolve().parents[2]
HERE = Path(__file__).parent


def _node() -> str:
    node = shutil.which("node")
    if node is None:
        pytest.fail("node is not installed: the browser modules' tests need Node 20 or later")
    return node


def test_node_unit_tests_pass() -> None:
    files = sorted(str(p) for p in HERE.glob("*.test.js"))
    assert len(files) >= 3, files
    proc = subprocess.run(
        [_node(), "--test", *files], cwd=REPO, capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-2000:]
    assert "# fail 0" in proc.stdout


def _js_estimate(mission: dict[str, Any], defaults: dict[str, float]) -> list[dict[str, Any]]:
    """The editor's figures for each route of ``mission`` (estimate.js under Node)."""
    module = (REPO / "static" / "js" / "estimate.js").as_uri()
    script = f"""
import {{ missionRobot, routeEstimate }} from {json.dumps(module)};
const mission = {json.dumps(mission)};
const robot = missionRobot({json.dumps(defaults)}, mission);
const out = mission.routes.map((r, i) => routeEstimate(r, robot, i === 0 ? mission.origin : null));
console.log(JSON.stringify(out));
"""
    proc = subprocess.run(
        [_node(), "--input-type=module", "-e", script],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 0, proc.stderr
    result: list[dict[str, Any]] = json.loads(proc.stdout)
    return result


def test_quick_estimate_matches_the_planner_with_robot_overrides() -> None:
    wp = [{"lat": 51.18 + 0.0004 * i, "lon": -2.03 + 0.0003 * (i % 2)} for i in range(6)]
    wp[2] = {**wp[2], "pause_s": 7.0, "scan": {"sweep_deg": 120.0, "rate_deg_s": 20.0}}
    wp[3] = {**wp[3], "speed_mps": 1.6}
    mission = {
        "format": "weed-mission",
        "version": 1,
        "name": "cross-check",
        "origin": {"lat": 51.1797, "lon": -2.0302},
        "routes": [
            {"id": "primary", "speed": "conservative", "waypoints": wp},
            {"id": "backup", "speed": "maximum", "waypoints": wp[::-1]},
        ],
        "settings": {
            "time_budget_s": 3600,
            "robot": {"conservative_speed_mps": 0.45, "max_body_accel_mps2": 0.3},
        },
    }
    defaults = RobotConfig().model_dump(
        include={"conservative_speed_mps", "maximum_speed_mps", "max_body_accel_mps2"}
    )
    js = _js_estimate(mission, defaults)
    py = estimate_mission(Mission.model_validate(mission)).routes
    for mine, theirs in zip(js, py, strict=True):
        # Spherical against WGS84 distances: well under a part in a thousand at this latitude.
        assert mine["distance_m"] == pytest.approx(theirs.distance_m, rel=3e-3)
        assert mine["time_s"] == pytest.approx(theirs.total_time_s, rel=3e-3)
    # The overrides matter: at the default speeds the primary route would be far quicker.
    plain = _js_estimate({**mission, "settings": {"time_budget_s": 3600}}, defaults)
    assert plain[0]["time_s"] < 0.7 * js[0]["time_s"]


def test_quick_estimate_and_planner_both_drive_a_too_fast_plan_at_the_maximum() -> None:
    wp = [{"lat": 51.18 + 0.0009 * i, "lon": -2.03} for i in range(4)]
    wp[1] = {**wp[1], "speed_mps": 5.0}  # the robot's maximum is 2 m/s
    fast = {
        "format": "weed-mission",
        "version": 1,
        "name": "too fast",
        "origin": {"lat": 51.18, "lon": -2.03},
        "routes": [{"id": "primary", "speed": 4.0, "waypoints": wp}],
    }
    capped = {**fast, "routes": [{"id": "primary", "speed": "maximum", "waypoints": [
        {**w, "speed_mps": 2.0} if "speed_mps" in w else w for w in wp
    ]}]}  # fmt: skip
    defaults = RobotConfig().model_dump(
        include={"conservative_speed_mps", "maximum_speed_mps", "max_body_accel_mps2"}
    )
    py_fast = estimate_mission(Mission.model_validate(fast)).total_time_s
    py_capped = estimate_mission(Mission.model_validate(capped)).total_time_s
    assert py_fast == pytest.approx(py_capped, rel=1e-9)
    assert _js_estimate(fast, defaults)[0]["time_s"] == pytest.approx(py_fast, rel=3e-3)


def test_the_browser_reads_outcomes_as_the_service_does() -> None:
    from weed_core.outcome import outcome_text

    outcomes = ["completed", "failed/disabled", "failed/blocked", "error", "cancelled", None]
    module = (REPO / "static" / "js" / "outcome.js").as_uri()
    script = (
        f"import {{ outcomeText }} from {json.dumps(module)};"
        f"console.log(JSON.stringify({json.dumps(outcomes)}.map(outcomeText)));"
    )
    proc = subprocess.run(
        [_node(), "--input-type=module", "-e", script],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout) == [outcome_text(o) for o in outcomes]
