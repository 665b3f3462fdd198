"""The example missions of missions/ (the paper's section 6 events) simulated to their outcome.

Each test asserts what the paper reports for that event, or what the lesson it teaches
predicts for a variant of it (no backups, conservative speed, a route round the bank).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from shapely.geometry import LineString, Polygon

from weed_core.geo import LocalFrame
from weed_core.mission.formats import load_mission
from weed_core.mission.model import Mission
from weed_core.sim import run
from weed_core.sim.recorder import MemoryRecorder

# Each test simulates a whole example mission.
pytestmark = pytest.mark.slow

MISSIONS = Path(__file__).resolve().parent.parent / "missions"


def _load(name: str) -> Mission:
    path = MISSIONS / f"{name}.mission.json"
    if not path.exists():
        pytest.skip(f"{path.name} is not in missions/ yet")
    return load_mission(path)


def _variant(m: Mission, **changes: Any) -> Mission:
    data = m.model_dump(mode="json")
    data.update(changes)
    return Mission.model_validate(data)


@pytest.fixture(scope="module")
def finale() -> tuple[Mission, dict[str, Any], MemoryRecorder]:
    m = _load("mod-finale")
    rec = MemoryRecorder()
    s = run(m, seed=1, recorder=rec).summary
    return m, s, rec


def test_finale_fence_stalls_the_primary_and_a_backup_completes(
    finale: tuple[Mission, dict[str, Any], MemoryRecorder],
) -> None:
    m, s, rec = finale
    assert s["status"] == "completed", s
    sw = s["route_switches"]
    assert sw and sw[0]["from"] == "primary" and sw[0]["reason"] == "progress_timeout"
    assert s["final_route"] != "primary"
    # the switch comes within the progress allowance of the robot first being stopped
    stops = [e.t_s for e in rec.events if e.kind == "avoidance_start" and e.t_s <= sw[0]["t_s"]]
    last_wp = max(
        e.t_s
        for e in rec.events
        if e.kind == "waypoint_reached" and e.data.get("route") == "primary"
    )
    first_stop = min(t for t in stops if t > last_wp)
    assert sw[0]["t_s"] - first_stop <= m.settings.progress.time_allowance_s
    assert s["sim_time_s"] < m.settings.time_budget_s


def test_finale_maximum_speed_derates_the_drivers(
    finale: tuple[Mission, dict[str, Any], MemoryRecorder],
) -> None:
    _, s, rec = finale
    assert s["derated_time_s"] > 60.0
    assert s["peak_driver_temp_c"] >= 70.0
    assert any(e.kind == "derate" for e in rec.events)


def test_finale_without_backups_fails_blocked_as_the_paper_did() -> None:
    m = _load("mod-finale")
    primary_only = _variant(m, routes=[m.routes[0].model_dump(mode="json")])
    s = run(primary_only, seed=1).summary
    assert (s["status"], s["reason"]) == ("failed", "blocked")
    assert s["route_switches"] == []


def test_finale_at_conservative_speed_does_not_derate() -> None:
    m = _load("mod-finale")
    routes = [{**r.model_dump(mode="json"), "speed": "conservative"} for r in m.routes]
    s = run(_variant(m, routes=routes), seed=1).summary
    assert s["derated_time_s"] == 0.0
    assert s["peak_driver_temp_c"] < 70.0


def test_qualifying_2_identifies_the_technical() -> None:
    m = _load("mod-qe2-technical")
    s = run(m, seed=1).summary
    assert s["status"] == "completed"
    technicals = {t.id for t in m.world.targets if t.kind == "technical"}
    assert technicals & {t["id"] for t in s["targets_identified"]}


def test_qualifying_3_ends_disabled_at_the_bank() -> None:
    m = _load("mod-qe3-village")
    s = run(m, seed=1).summary
    assert (s["status"], s["reason"]) == ("failed", "disabled")


def test_qualifying_3_route_that_avoids_the_bank_is_not_disabled() -> None:
    m = _load("mod-qe3-village")
    frame = LocalFrame(m.origin.lat, m.origin.lon)
    banks = [
        Polygon([frame.to_local(p.lat, p.lon) for p in h.points]).buffer(10.0)
        for h in m.world.hazards
    ]
    wps = list(m.routes[0].waypoints)
    # drop waypoints until no leg (nor the start) touches a bank
    changed = True
    while changed:
        changed = False
        pts = [(0.0, 0.0)] + [frame.to_local(w.lat, w.lon) for w in wps]
        for k in range(1, len(pts)):
            if any(LineString([pts[k - 1], pts[k]]).intersects(b) for b in banks):
                del wps[k - 1]  # the waypoint this leg runs to
                changed = True
                break
    assert len(wps) >= 2
    route = {
        **m.routes[0].model_dump(mode="json"),
        "waypoints": [w.model_dump(mode="json") for w in wps],
    }
    s = run(_variant(m, routes=[route]), seed=1).summary
    assert s["reason"] != "disabled", s


def test_qualifying_1_with_twenty_scans_takes_far_longer_than_the_lean_run() -> None:
    lean = run(_load("mod-qe1-road"), seed=1).summary
    scans_m = _load("mod-qe1-road-scans")
    scans = run(scans_m, seed=1).summary
    assert lean["status"] == scans["status"] == "completed"
    assert sum(1 for w in scans_m.routes[0].waypoints if w.scan) >= 15
    assert scans["sim_time_s"] > 2.0 * lean["sim_time_s"]
