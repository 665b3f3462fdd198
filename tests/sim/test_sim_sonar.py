"""Sonar slow-down: hysteresis on the front sector and on the slowed state, events on change."""

from __future__ import annotations

import itertools

from simkit import box, mission, route

from weed_core.sim import run
from weed_core.sim.recorder import MemoryRecorder


def _run_past_a_wall(offset_m: float, seed: int) -> MemoryRecorder:
    """Drive 60 m east past a 30 m wall ``offset_m`` to the left of the track."""
    m = mission(
        [route("p", [(0, 0), (60, 0)])],
        obstacles=[box("wall", 15, offset_m, 45, offset_m + 0.3, kind="building", height_m=3)],
    )
    rec = MemoryRecorder()
    s = run(m, seed=seed, recorder=rec).summary
    assert s["status"] == "completed", s
    return rec


def test_a_wall_alongside_slows_the_robot_once_without_chatter() -> None:
    for seed in (1, 2, 3):
        rec = _run_past_a_wall(1.6, seed)
        kinds = [e.kind for e in rec.events if e.kind in ("sonar_slow", "sonar_clear")]
        # Slowed once along the wall, cleared once past it: not a flip every ranging.
        assert kinds == ["sonar_slow", "sonar_clear"], (seed, kinds)
        ks = [s.speed_scale_k for s in rec.states if s.mode == "leg"]
        assert min(ks) < 0.8  # it did slow down
        slowed = [k < 1.0 for k in ks]
        flips = sum(a != b for a, b in itertools.pairwise(slowed))
        assert flips <= 4, (seed, flips)


def test_slow_and_clear_events_alternate_and_carry_the_range() -> None:
    rec = _run_past_a_wall(1.8, 4)
    events = [e for e in rec.events if e.kind in ("sonar_slow", "sonar_clear")]
    assert events and events[0].kind == "sonar_slow"
    for a, b in itertools.pairwise(events):
        assert a.kind != b.kind
    assert all(e.data["range_m"] < 2.5 for e in events if e.kind == "sonar_slow")
    assert all(e.data["range_m"] is None or e.data["range_m"] >= 3.0 for e in events[1::2])
