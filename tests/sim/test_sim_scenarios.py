"""Scenario tests of the closed loop: each asserts what the run shows, not just that it ran.

Missions are built in local metres (tests/simkit.py) so each scenario isolates one behaviour;
the example missions in missions/ are simulated by test_sim_missions.py.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from simkit import BACKUP, FENCE_WORLD, GAP_BUILDINGS, PRIMARY, box, mission, poly, route

from weed_core.runlog.data import from_memory
from weed_core.sim import run
from weed_core.sim.recorder import MemoryRecorder


def _run(m: Any, seed: int = 1) -> tuple[dict[str, Any], MemoryRecorder]:
    rec = MemoryRecorder()
    result = run(m, seed=seed, recorder=rec)
    assert rec.summary == result.summary
    return result.summary, rec


def _kinds(rec: MemoryRecorder, kind: str) -> list[Any]:
    return [e for e in rec.events if e.kind == kind]


def test_fence_stalls_primary_and_backup_route_completes() -> None:
    m = mission([PRIMARY, BACKUP], obstacles=GAP_BUILDINGS, world=FENCE_WORLD)
    s, rec = _run(m)
    assert s["status"] == "completed", s
    assert [(r["from"], r["to"]) for r in s["route_switches"]] == [("primary", "backup")]
    stall_t = _kinds(rec, "avoidance_start")[0].t_s  # first time the fence stopped the robot
    switch_t = s["route_switches"][0]["t_s"]
    allowance = m.settings.progress.time_allowance_s
    assert 0 < switch_t - stall_t <= allowance
    assert s["waypoints_reached"]["backup"] >= 2
    assert s["final_route"] == "backup"
    # the robot never crossed the fence line on the primary's way
    data = from_memory(rec)
    on_primary = data.route_index == 0
    assert np.all(data.x_m[on_primary] < 100.0)
    assert s["min_clearance_m"] is not None and s["min_clearance_m"] > 0.0


def test_fence_without_backups_fails_blocked() -> None:
    m = mission([PRIMARY], obstacles=GAP_BUILDINGS, world=FENCE_WORLD)
    s, rec = _run(m)
    assert (s["status"], s["reason"]) == ("failed", "blocked")
    assert _kinds(rec, "progress_timeout")
    assert s["route_switches"] == []
    assert s["sim_time_s"] < m.settings.time_budget_s


def test_robot_stops_at_an_obstacle_it_cannot_hear() -> None:
    # Sonar off: nothing slows the robot, so the wall itself must stop it.
    m = mission(
        [route("p", [(0, 0), (40, 0)])],
        world={"obstacles": [box("wall", 20, -10, 21, 10, kind="wall")]},
        settings={"progress": {"time_allowance_s": 20}, "robot": {"sonar": {"count": 0}}},
    )
    s, rec = _run(m)
    data = from_memory(rec)
    assert s["reason"] == "blocked"
    assert s["blocked_time_s"] > 5.0
    assert data.x_m.max() < 20.0  # body centre stays a body radius short of the wall
    assert s["min_clearance_m"] >= -1e-6


def test_scan_identifies_the_technical_behind_the_robot() -> None:
    # The truck stands off the track, behind the scan point: only the 360-degree scan sees it.
    targets = [{"id": "technical", "kind": "technical", **_ll(10, 15)}]
    scan = {"scan": {"sweep_deg": 360, "rate_deg_s": 45}}
    with_scan = mission([route("p", [(0, 0), (30, 0)], wp=[{}, scan])], world={"targets": targets})
    without = mission([route("p", [(0, 0), (30, 0)])], world={"targets": targets})
    s, rec = _run(with_scan)
    assert [t["id"] for t in s["targets_identified"]] == ["technical"]
    frames = [f for f in rec.frames if f.scan_id == "p:1"]
    assert len(frames) >= 360 / 15  # a frame every frame_step_deg, each with its pose
    assert any("technical" in f.targets_in_view for f in frames)
    assert _kinds(rec, "target_identified")
    s2, _ = _run(without)
    assert s2["targets_identified"] == []


def test_building_blocks_the_cameras_line_of_sight() -> None:
    targets = [{"id": "sniper", "kind": "sniper", **_ll(30, 20)}]
    scan = {"scan": {"sweep_deg": 360, "rate_deg_s": 60}}
    open_ground = mission(
        [route("p", [(0, 0), (30, 0)], wp=[{}, scan])], world={"targets": targets}
    )
    hidden = mission(
        [route("p", [(0, 0), (30, 0)], wp=[{}, scan])],
        obstacles=[box("house", 20, 8, 40, 12, kind="building", height_m=5)],
        world={"targets": targets},
    )
    assert [t["id"] for t in _run(open_ground)[0]["targets_identified"]] == ["sniper"]
    assert _run(hidden)[0]["targets_identified"] == []


def _ll(x: float, y: float) -> dict[str, float]:
    from simkit import ll

    return ll(x, y)


BANK = poly("bank", [(40, -20), (50, -20), (50, 20), (40, 20)], kind="steep_bank")


def test_steep_bank_disables_the_robot_unless_the_route_avoids_it() -> None:
    through = mission([route("p", [(0, 0), (80, 0)])], world={"hazards": [BANK]})
    s, rec = _run(through)
    assert (s["status"], s["reason"]) == ("failed", "disabled")
    end = from_memory(rec)
    assert 39.0 < end.x_m[-1] < 42.0  # it drove off the edge: the sonar never saw the bank
    assert _kinds(rec, "disabled")
    around = mission(
        [route("p", [(0, 0), (30, -30), (60, -30), (80, 0)])], world={"hazards": [BANK]}
    )
    s2, _ = _run(around)
    assert s2["status"] == "completed"


@pytest.mark.slow
def test_twenty_scans_take_far_longer_than_the_lean_route() -> None:
    pts = [(25.0 * i, 0.0) for i in range(21)]
    scan = {"scan": {"sweep_deg": 360, "rate_deg_s": 30}}
    lean = mission([route("lean", [pts[0], pts[-1]])])
    scans = mission([route("scans", pts, wp=[scan] * len(pts))])
    s_lean, _ = _run(lean)
    s_scans, rec = _run(scans)
    assert s_lean["status"] == s_scans["status"] == "completed"
    assert len(_kinds(rec, "scan_end")) == 21
    # 21 scans of 12 s plus 20 stops and starts
    assert s_scans["sim_time_s"] > 1.35 * s_lean["sim_time_s"]
    assert s_scans["sim_time_s"] - s_lean["sim_time_s"] > 21 * 12.0


# Heat capacity cut 17x so the drivers reach their steady temperature in about a minute
# instead of twenty (the time constant scales with it; the steady temperature does not).
FAST_HEAT = {"thermal": {"heat_capacity_jpk": 5.0}}


@pytest.mark.parametrize(("speed", "derates"), [("maximum", True), ("conservative", False)])
def test_maximum_speed_derates_the_drivers_and_conservative_does_not(
    speed: str, derates: bool
) -> None:
    m = mission([route("p", [(0, 0), (600, 0)], speed=speed)], settings={"robot": FAST_HEAT})
    s, rec = _run(m)
    assert (s["derated_time_s"] > 0) is derates, s
    assert bool(_kinds(rec, "derate")) is derates
    if derates:
        data = from_memory(rec)
        assert data.derate_factor.min() < 1.0
        assert s["peak_driver_temp_c"] >= 70.0


def _zigzag(spacing_m: float, seed: int) -> tuple[float, float]:
    n = int(120 / spacing_m)
    pts = [(spacing_m * i, 0.0) for i in range(n + 1)]
    m = mission([route("p", pts)], settings={"waypoint_radius_m": 1.0})
    _, rec = _run(m, seed)
    d = from_memory(rec)
    moving = d.speed_mps > 0.2
    path = float(np.sum(np.hypot(np.diff(d.x_m), np.diff(d.y_m))))
    straight = float(d.x_m[-1] - d.x_m[0])
    return path / straight, float(np.std(np.unwrap(d.yaw_rad[moving])))


def test_close_waypoints_with_gps_noise_zigzag_more_than_spaced_ones() -> None:
    close = [_zigzag(3.0, seed) for seed in (1, 2)]
    spaced = [_zigzag(40.0, seed) for seed in (1, 2)]
    ratio_close = np.mean([c[0] for c in close])
    ratio_spaced = np.mean([c[0] for c in spaced])
    yaw_close = np.mean([c[1] for c in close])
    yaw_spaced = np.mean([c[1] for c in spaced])
    # Each short leg starts at the (noisy) estimate, so its direction is off by the estimate's
    # error over a few metres: the body weaves; over 40 m legs the same error barely turns it.
    assert yaw_close > 2.5 * yaw_spaced
    assert ratio_close >= ratio_spaced


def test_same_seed_same_samples_different_seed_different_noise() -> None:
    m = mission(
        [route("p", [(0, 0), (40, 0), (40, 20)])],
        world={"obstacles": [box("car", 20, 3, 24, 5, kind="vehicle")]},
    )
    a = MemoryRecorder()
    b = MemoryRecorder()
    c = MemoryRecorder()
    run(m, seed=7, recorder=a)
    run(m, seed=7, recorder=b)
    run(m, seed=8, recorder=c)
    assert a.states == b.states and a.fixes == b.fixes and a.sonars == b.sonars
    assert a.compasses == b.compasses and a.events[:-1] == b.events[:-1]
    assert a.summary is not None and b.summary is not None
    assert {k: v for k, v in a.summary.items() if "wall" not in k and "real" not in k} == {
        k: v for k, v in b.summary.items() if "wall" not in k and "real" not in k
    }
    assert [f.x_m for f in a.fixes[:10]] != [f.x_m for f in c.fixes[:10]]


def test_perfect_sensing_estimate_is_the_truth() -> None:
    m = mission([route("p", [(0, 0), (30, 0)])], settings={"perfect_sensing": True})
    s, rec = _run(m)
    d = from_memory(rec)
    assert s["status"] == "completed"
    assert np.array_equal(d.est_x_m, d.x_m) and np.array_equal(d.est_y_m, d.y_m)
    fix = rec.fixes[40]
    assert fix.sigma_m == 0.0


def test_filtered_estimate_beats_raw_gps() -> None:
    m = mission([route("p", [(0, 0), (150, 0), (150, 60)])])
    _, rec = _run(m, seed=3)
    d = from_memory(rec)
    est_err = np.hypot(d.est_x_m - d.x_m, d.est_y_m - d.y_m)
    gx = np.interp(d.gps_t_s, d.t_s, d.x_m)
    gy = np.interp(d.gps_t_s, d.t_s, d.y_m)
    gps_err = np.hypot(d.gps_x_m - gx, d.gps_y_m - gy)
    assert np.sqrt(np.mean(est_err**2)) < np.sqrt(np.mean(gps_err**2))
    yaw_err = np.abs(np.angle(np.exp(1j * (d.est_yaw_rad - d.yaw_rad))))
    assert np.degrees(np.mean(yaw_err)) < 6.0


def test_hold_heading_faces_away_from_the_travel() -> None:
    # Travel east while the camera looks north (compass 0): the body is 90 deg off the track.
    m = mission(
        [route("p", [(0, 0), (60, 0)], heading={"mode": "hold", "heading_deg": 0})],
        settings={"perfect_sensing": True},
    )
    s, rec = _run(m)
    d = from_memory(rec)
    mid = (d.x_m > 15) & (d.x_m < 45)
    assert s["status"] == "completed"
    assert np.all(np.abs(d.yaw_rad[mid] - math.pi / 2) < math.radians(5))
    assert np.all(np.abs(d.y_m[mid]) < 0.5)


def test_geofence_breach_is_an_event_not_an_abort() -> None:
    fence = {"points": [_ll(-10, -10), _ll(20, -10), _ll(20, 10), _ll(-10, 10)]}
    m = mission([route("p", [(0, 0), (40, 0)])], geofence=fence)
    s, rec = _run(m)
    assert s["status"] == "completed"
    assert len(_kinds(rec, "geofence_breach")) == 1


def test_budget_ends_the_mission() -> None:
    m = mission([route("p", [(0, 0), (500, 0)])], settings={"time_budget_s": 60})
    s, rec = _run(m)
    assert (s["status"], s["reason"]) == ("failed", "budget")
    assert 60.0 <= s["sim_time_s"] <= 60.1
    assert _kinds(rec, "budget_exceeded")


def test_progress_callback_and_cancel() -> None:
    m = mission([route("p", [(0, 0), (300, 0)])])
    calls: list[tuple[float, float]] = []
    result = run(m, progress=lambda f, t: calls.append((f, t)), cancel=lambda: len(calls) > 3)
    assert result.reason == "cancelled"
    assert len(calls) >= 4 and all(0.0 <= f <= 1.0 for f, _ in calls)
    assert [t for _, t in calls] == sorted(t for _, t in calls)
    fractions = [f for f, _ in calls]
    assert fractions == sorted(fractions) and fractions[-1] > fractions[0]  # moves along the leg


def test_spin_heading_turns_the_body_while_it_travels_straight() -> None:
    m = mission(
        [route("p", [(0, 0), (40, 0)], heading={"mode": "spin", "rate_deg_s": 45})],
        settings={"perfect_sensing": True},
    )
    s, rec = _run(m)
    d = from_memory(rec)
    mid = (d.x_m > 10) & (d.x_m < 30)
    turned = np.unwrap(d.yaw_rad[mid])
    rate = np.polyfit(d.t_s[mid], turned, 1)[0]
    assert s["status"] == "completed"
    assert math.isclose(rate, -math.radians(45), rel_tol=0.05)  # clockwise, as in the file
    assert np.max(np.abs(d.y_m[mid])) < 0.5  # the centroid still runs along the line


def test_look_at_keeps_the_camera_on_the_point() -> None:
    poi = _ll(20, 20)
    m = mission(
        [route("p", [(0, 0), (40, 0)], heading={"mode": "look_at", **poi})],
        settings={"perfect_sensing": True},
    )
    _, rec = _run(m)
    d = from_memory(rec)
    mid = (d.x_m > 5) & (d.x_m < 35)
    bearing = np.arctan2(20 - d.y_m[mid], 20 - d.x_m[mid])
    err = np.angle(np.exp(1j * (d.yaw_rad[mid] - bearing)))
    # Passing the point, travel swings through 90 deg off the body x axis and the modules
    # flip (+-90 deg limit): a short wobble of the body, as the real robot has.
    assert np.degrees(np.percentile(np.abs(err), 90)) < 3.0
    assert np.degrees(np.max(np.abs(err))) < 30.0


def test_pan_swings_the_body_about_the_track() -> None:
    m = mission(
        [
            route(
                "p",
                [(0, 0), (60, 0)],
                heading={"mode": "pan", "amplitude_deg": 40, "period_s": 10},
            )
        ],
        settings={"perfect_sensing": True},
    )
    _, rec = _run(m)
    d = from_memory(rec)
    mid = (d.x_m > 10) & (d.x_m < 50)
    yaw = np.degrees(d.yaw_rad[mid])
    assert 30 < yaw.max() < 45 and -45 < yaw.min() < -30


def test_drivers_that_cannot_shed_heat_shut_down_and_end_the_run_overheated() -> None:
    # Graded derating normally holds the drivers below shutdown (the speed, and so the current,
    # falls with each step). Drivers with almost no cooling (thermal resistance 120 K/W against
    # 14) overheat even at the lowest step; the small heat capacity makes it take a minute.
    hot = {"thermal": {"heat_capacity_jpk": 1.0, "thermal_resistance_kpw": 120.0}}
    m = mission([route("p", [(0, 0), (800, 0)], speed="maximum")], settings={"robot": hot})
    s, rec = _run(m)
    assert (s["status"], s["reason"]) == ("failed", "overheated"), s
    kinds = [e.kind for e in rec.events]
    assert "shutdown" in kinds and kinds.index("derate") < kinds.index("shutdown")
    assert s["peak_driver_temp_c"] >= 110.0


def test_header_carries_mission_config_seed_and_map() -> None:
    m = mission([route("p", [(0, 0), (10, 0)])], name="header")
    rec = MemoryRecorder()
    run(m, seed=11, recorder=rec)
    h = rec.header
    assert h is not None and h.seed == 11 and h.mission["name"] == "header"
    assert h.robot_config["control_rate_hz"] == 50.0
    assert h.mission_geojson is not None
    roles = {f["properties"]["role"] for f in h.mission_geojson["features"]}
    assert "route" in roles
    # time order of everything streamed
    times = [s.t_s for s in rec.states]
    assert times == sorted(times) and rec.events[0].kind == "mission_start"
    assert rec.events[-1].kind == "mission_end"


@pytest.mark.parametrize("seed", [1, 2])
def test_the_robot_never_enters_an_obstacle_in_clutter(seed: int) -> None:
    import shapely
    from shapely.geometry import Point
    from simkit import FRAME

    from weed_core.world import build_world

    rng = np.random.default_rng(seed)
    cars = []
    for k in range(40):
        x, y = rng.uniform(10, 90), rng.uniform(-15, 15)
        cars.append(box(f"car{k}", x, y, x + 4.5, y + 1.8, kind="vehicle"))
    m = mission(
        [route("p", [(0, 0), (100, 0)])],
        world={"obstacles": cars},
        settings={"progress": {"time_allowance_s": 30}},
    )
    s, rec = _run(m, seed)
    obstacles = shapely.unary_union(build_world(m, FRAME).obstacles)
    body_r = 0.2309 + 0.08
    clear = min(obstacles.distance(Point(q.x_m, q.y_m)) for q in rec.states)
    assert clear >= body_r - 1e-6
    assert s["min_clearance_m"] is not None and s["min_clearance_m"] >= -1e-6
    assert s["avoidances"] > 0
