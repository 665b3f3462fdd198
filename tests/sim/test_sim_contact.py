"""Contact with obstacles the robot cannot hear: it stops into them and slides along them."""

from __future__ import annotations

import math
from typing import Any

from simkit import box, line, mission, route

from weed_core.runlog.data import from_memory
from weed_core.sim import run
from weed_core.sim.recorder import MemoryRecorder

DEAF = {"progress": {"time_allowance_s": 20}, "robot": {"sonar": {"count": 0}}}


def _run(m: Any, seed: int = 1) -> tuple[dict[str, Any], MemoryRecorder]:
    rec = MemoryRecorder()
    s = run(m, seed=seed, recorder=rec).summary
    return s, rec


def test_head_on_contact_stops_the_body_and_is_logged_once() -> None:
    m = mission(
        [route("p", [(0, 0), (40, 0)])],
        world={"obstacles": [box("wall", 20, -10, 21, 10, kind="wall")]},
        settings=DEAF,
    )
    s, rec = _run(m)
    contacts = [e for e in rec.events if e.kind == "contact"]
    assert s["contacts"] == len(contacts) >= 1
    assert s["blocked_time_s"] > 5.0
    # The first contact is at the wall's face, a body radius short of it.
    assert 19.0 < contacts[0].data["x_m"] < 20.0
    assert s["min_clearance_m"] >= -1e-6
    # Pressed into it, the robot stays in touch: far fewer contacts than blocked steps.
    assert s["contacts"] < s["blocked_time_s"] / 0.02 / 10


def test_an_oblique_wall_is_slid_along_instead_of_sticking() -> None:
    # A wall across the track at 45 deg: pushing east into it, the body slides north-east.
    wall = line("wall", [(10, -10), (30, 10)], kind="wall", width_m=0.2, height_m=2)
    m = mission([route("p", [(0, 0), (40, 0)])], world={"obstacles": [wall]}, settings=DEAF)
    s, rec = _run(m)
    assert s["contacts"] >= 1 and s["blocked_time_s"] > 1.0
    data = from_memory(rec)
    first = next(e for e in rec.events if e.kind == "contact")
    later = data.t_s > first.t_s
    # While pressed against it the body moved along the wall, well beyond the contact point.
    along = (data.x_m[later] - first.data["x_m"] + data.y_m[later] - first.data["y_m"]) / math.sqrt(
        2
    )
    assert along.max() > 3.0
    # ... and never through it: every state stays on the wall's west side.
    assert ((data.x_m - data.y_m) < 20.0).all()
    assert s["min_clearance_m"] >= -1e-6
