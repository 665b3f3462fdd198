"""The example missions of missions/ (the paper's section 6 events) simulated to their outcome.

Each test asserts what the paper reports for that event, or what the lesson it teaches
predicts for a variant of it (no backups, conservative speed, a route round the bank).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from shapely.geometry import LineString, Point, Polygon

from weed_core.geo import LocalFrame
from weed_core.mission.formats import load_mission
from weed_core.mission.model import Mission
from weed_core.robot.config import RobotConfig
from weed_core.sim import run
from weed_core.sim.recorder import MemoryRecorder

# Each test simulates a whole example mission.
pytestmark = pytest.mark.slow

MISSIONS = Path(__file__).resolve().parents[2] / "missions"
# The drivers' first derating step (the finale keeps the default robot), deg C.
FIRST_DERATE_C = RobotConfig().thermal.derate_steps[0][0]


# A simulated mission: the mission, its summary, and the recorder holding its events and states.
Simulated = tuple[Mission, dict[str, Any], MemoryRecorder]


def _load(name: str) -> Mission:
    return load_mission(MISSIONS / f"{name}.mission.json")


def _simulate(name: str, seed: int = 1) -> Simulated:
    """Simulate an example mission of missions/ with everything recorded."""
    m = _load(name)
    rec = MemoryRecorder()
    return m, run(m, seed=seed, recorder=rec).summary, rec


def _at(rec: MemoryRecorder, t_s: float) -> tuple[float, float]:
    """Return the true position of the last state sample at or before ``t_s``."""
    before = [st for st in rec.states if st.t_s <= t_s + 1e-9]
    return before[-1].x_m, before[-1].y_m


def _run_variant(m: Mission, **changes: Any) -> dict[str, Any]:
    """Simulate (seed 1) a copy of ``m`` with top-level fields replaced; its summary."""
    data = m.model_dump(mode="json")
    data.update(changes)
    return run(Mission.model_validate(data), seed=1).summary


def _local(m: Mission, points: Any) -> list[tuple[float, float]]:
    """Points with ``lat`` and ``lon`` in the mission's local frame (x east, y north, metres)."""
    frame = LocalFrame(m.origin.lat, m.origin.lon)
    return [frame.to_local(p.lat, p.lon) for p in points]


@pytest.fixture(scope="module")
def finale() -> Simulated:
    return _simulate("mod-finale")


def test_finale_fence_stalls_the_primary_and_a_backup_completes(finale: Simulated) -> None:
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


def test_finale_maximum_speed_derates_the_drivers(finale: Simulated) -> None:
    _, s, rec = finale
    assert s["derated_time_s"] > 60.0
    assert s["peak_driver_temp_c"] >= FIRST_DERATE_C
    assert any(e.kind == "derate" for e in rec.events)


def test_finale_without_backups_fails_blocked_as_the_paper_did() -> None:
    m = _load("mod-finale")
    s = _run_variant(m, routes=[m.routes[0].model_dump(mode="json")])
    assert (s["status"], s["reason"]) == ("failed", "blocked")
    assert s["route_switches"] == []


def test_finale_at_conservative_speed_does_not_derate() -> None:
    m = _load("mod-finale")
    routes = [{**r.model_dump(mode="json"), "speed": "conservative"} for r in m.routes]
    s = _run_variant(m, routes=routes)
    assert s["derated_time_s"] == 0.0
    assert s["peak_driver_temp_c"] < FIRST_DERATE_C


@pytest.mark.parametrize("seed", [1, 2])
def test_qualifying_2_identifies_the_technical_in_a_frame_of_the_final_scan(seed: int) -> None:
    m, s, rec = _simulate("mod-qe2-technical", seed)
    assert s["status"] == "completed", s
    (truck,) = [t.id for t in m.world.targets if t.kind == "technical"]
    final_scan = f"primary:{len(m.routes[0].waypoints) - 1}"
    (found,) = [t for t in s["targets_identified"] if t["id"] == truck]
    frames = [f for f in rec.frames if f.scan_id == final_scan and truck in f.targets_in_view]
    assert frames and abs(frames[0].t_s - found["t_s"]) < 1e-3
    # Driving in, the copse's trees and the field of view kept it unseen, not even detected.
    scan_start = next(
        e.t_s for e in rec.events if e.kind == "scan_start" and e.data["scan_id"] == final_scan
    )
    sightings = [e for e in rec.events if e.kind.startswith("target_") and e.data["id"] == truck]
    assert all(e.t_s >= scan_start for e in sightings)


@pytest.fixture(scope="module")
def qe3() -> Simulated:
    return _simulate("mod-qe3-village")


def test_qualifying_3_is_disabled_halfway_along_the_leg_into_the_park(qe3: Simulated) -> None:
    m, s, rec = qe3
    assert (s["status"], s["reason"]) == ("failed", "disabled")
    (bank,) = m.world.hazards
    (disabled,) = [e for e in rec.events if e.kind == "disabled"]
    assert bank.id in disabled.message
    wps = m.routes[0].waypoints
    leg = LineString(_local(m, wps[4:6]))
    end = Point(_at(rec, disabled.t_s))
    assert 0.3 < leg.project(end) / leg.length < 0.7
    assert leg.distance(end) < 8.0
    # It was on that leg: waypoints[4] had been reached.
    assert s["waypoints_reached"]["primary"] == 5


def test_qualifying_3_slows_for_and_avoids_the_unknown_car_before_the_bank(qe3: Simulated) -> None:
    m, _, rec = qe3
    (car,) = m.world.obstacles
    car_poly = Polygon(_local(m, car.points))
    disabled_t = next(e.t_s for e in rec.events if e.kind == "disabled")
    near_car = [
        e
        for e in rec.events
        if e.kind == "avoidance_start" and car_poly.distance(Point(_at(rec, e.t_s))) < 3.0
    ]
    assert near_car and near_car[0].t_s < disabled_t
    slowed = [e.t_s for e in rec.events if e.kind == "sonar_slow" and e.t_s <= near_car[0].t_s]
    assert slowed and near_car[0].t_s - slowed[-1] < 30.0  # the sonar slowed it on the way in
    assert not [e for e in rec.events if e.kind == "contact"]  # avoided, not hit


def test_qualifying_3_route_that_avoids_the_bank_is_not_disabled() -> None:
    m = _load("mod-qe3-village")
    banks = [Polygon(_local(m, h.points)).buffer(10.0) for h in m.world.hazards]
    wps = list(m.routes[0].waypoints)
    # drop waypoints until no leg (nor the start) touches a bank
    changed = True
    while changed:
        changed = False
        pts = [(0.0, 0.0), *_local(m, wps)]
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
    s = _run_variant(m, routes=[route])
    assert s["reason"] != "disabled", s


def test_qualifying_1_with_twenty_scans_takes_far_longer_than_the_lean_run() -> None:
    lean = run(_load("mod-qe1-road"), seed=1).summary
    scans_m = _load("mod-qe1-road-scans")
    scans = run(scans_m, seed=1).summary
    assert lean["status"] == scans["status"] == "completed"
    assert sum(1 for w in scans_m.routes[0].waypoints if w.scan) >= 15
    assert scans["sim_time_s"] > 2.0 * lean["sim_time_s"]
