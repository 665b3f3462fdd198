"""Planner warnings fire on crafted missions and stay quiet on clean ones; estimates add up."""

from __future__ import annotations

import pytest
from mission_samples import ORIGIN, box, ll, wp

from weed_core.mission.checks import check_mission, estimate_mission
from weed_core.mission.estimate import leg_time_s
from weed_core.mission.model import (
    Geofence,
    LatLon,
    Mission,
    NoGoArea,
    Obstacle,
    Route,
    Scan,
    Settings,
    World,
)


def _mission(*routes: Route, **kwargs: object) -> Mission:
    return Mission(origin=LatLon(lat=ORIGIN[0], lon=ORIGIN[1]), routes=routes, **kwargs)  # type: ignore[arg-type]


def _codes(mission: Mission) -> list[str]:
    return [w.code for w in check_mission(mission)]


def clean() -> Mission:
    """A 200 m L with an obstacle and a no-go area beside it, inside a geofence, one backup."""
    primary = Route(id="primary", waypoints=(wp(0, 0), wp(100, 0), wp(100, 100)))
    backup = Route(id="backup", waypoints=(wp(50, 0), wp(50, 60), wp(100, 100)))
    return _mission(
        primary,
        backup,
        obstacles=(Obstacle(id="house", points=box(20, 30, 10, 10)),),
        nogo=(NoGoArea(id="pond", points=box(80, 50, 10, 10)),),
        geofence=Geofence(points=box(50, 50, 300, 300)),
        # the world is the simulator's: a fence across the route is no planner warning
        world=World(
            obstacles=(Obstacle(id="fence", shape="line", points=(ll(60, -5), ll(60, 5))),)
        ),
    )


def test_clean_mission_has_no_warnings() -> None:
    assert check_mission(clean()) == []


def test_close_waypoints_warn_with_position_between_them() -> None:
    m = clean()
    close = Route(id="primary", waypoints=(wp(0, 0), wp(3, 0), wp(100, 0), wp(100, 100)))
    m = m.model_copy(update={"routes": (close, m.routes[1])})
    (w,) = check_mission(m)
    assert (w.code, w.item, w.field) == (
        "close_waypoints",
        "route 'primary' waypoint 2",
        "lat/lon",
    )
    assert "3.0 m" in w.message and "zig-zag" in w.message
    mid = ll(1.5, 0)
    assert w.lat == pytest.approx(mid.lat, abs=1e-7) and w.lon == pytest.approx(mid.lon, abs=1e-7)


def test_close_waypoints_are_fine_with_perfect_sensing() -> None:
    close = Route(id="primary", waypoints=(wp(0, 0), wp(3, 0)))
    assert _codes(_mission(close, settings=Settings(perfect_sensing=True))) == []
    assert _codes(_mission(close)) == ["close_waypoints"]


def test_scans_that_eat_the_budget_warn() -> None:
    scans = tuple(wp(30 * i, 0, scan=Scan(rate_deg_s=10)) for i in range(12))  # 36 s each
    m = _mission(Route(id="primary", waypoints=scans), settings=Settings(time_budget_s=1200))
    codes = _codes(m)
    assert "scan_time" in codes
    (w,) = [w for w in check_mission(m) if w.code == "scan_time"]
    assert "12 scans take 432 s, 36% of the 1200 s budget" in w.message


def test_over_budget_names_where_time_runs_out() -> None:
    route = Route(id="primary", waypoints=(wp(0, 0), wp(400, 0), wp(800, 0)))
    m = _mission(route, settings=Settings(time_budget_s=600))  # about 1002 s at 0.8 m/s
    (w,) = check_mission(m)
    assert (w.code, w.item, w.field) == ("over_budget", "settings", "time_budget_s")
    assert "near waypoint 3 of route 'primary'" in w.message
    tight = _mission(route, settings=Settings(time_budget_s=1100))
    assert _codes(tight) == ["tight_budget"]


def test_leg_through_obstacle_and_nogo_warns_at_the_crossing() -> None:
    m = clean()
    m = m.model_copy(
        update={
            "obstacles": (Obstacle(id="house", points=box(50, 0, 10, 10)),),
            "nogo": (NoGoArea(id="pond", points=box(100, 50, 10, 10)),),
        }
    )
    warnings = check_mission(m)
    assert [(w.code, w.item) for w in warnings] == [
        ("crosses_obstacle", "route 'primary' waypoint 2"),
        ("crosses_nogo", "route 'primary' waypoint 3"),
        ("crosses_obstacle", "route 'backup' waypoint 2"),
    ]
    assert "the leg to waypoint 2 passes through obstacle 'house'" in warnings[0].message
    assert {w.severity for w in warnings} == {"error"}
    assert (warnings[0].route, warnings[0].waypoint) == (0, 1)
    house = box(50, 0, 10, 10)
    assert house[0].lat <= warnings[0].lat <= house[2].lat


def test_line_obstacle_counts_with_its_width() -> None:
    wall = Obstacle(id="wall", shape="line", points=(ll(50, 0.7), ll(60, 0.7)), width_m=1.0)
    m = _mission(Route(id="primary", waypoints=(wp(0, 0), wp(100, 0))), obstacles=(wall,))
    assert _codes(m) == ["crosses_obstacle"]  # 0.7 m off < 0.5 m half width + 0.31 m robot radius
    far = wall.model_copy(update={"points": (ll(50, 1.5), ll(60, 1.5))})
    assert _codes(m.model_copy(update={"obstacles": (far,)})) == []


def test_leaving_the_geofence_warns() -> None:
    m = clean().model_copy(update={"geofence": Geofence(points=box(50, 20, 200, 100))})
    w, backup = check_mission(m)
    assert (w.code, w.item) == ("leaves_geofence", "route 'primary' waypoint 3")
    assert (backup.code, backup.item) == ("leaves_geofence", "route 'backup' waypoint 3")
    assert w.severity == backup.severity == "error"
    edge = ll(100, 70)  # where the leg north crosses the fence's north edge
    assert w.lat == pytest.approx(edge.lat, abs=1e-7) and w.lon == pytest.approx(edge.lon, abs=1e-7)


def test_backup_that_does_not_connect_warns_at_both_ends() -> None:
    m = clean()
    stray = Route(id="backup", waypoints=(wp(50, -80), wp(200, 100)))
    m = m.model_copy(update={"routes": (m.routes[0], stray), "geofence": None})
    warnings = check_mission(m)
    assert [w.code for w in warnings] == ["backup_start", "backup_end"]
    assert "starts 80 m from route 'primary'" in warnings[0].message
    assert warnings[1].item == "route 'backup' waypoint 2"
    assert {w.severity for w in warnings} == {"warning"}


def test_leg_time_is_trapezoidal_or_triangular() -> None:
    assert leg_time_s(100.0, 0.8, 1.0) == pytest.approx(125.8)
    assert leg_time_s(0.25, 1.0, 1.0) == pytest.approx(1.0)  # 0.125 m up in 0.5 s, then down
    assert leg_time_s(0.0, 1.0, 1.0) == 0.0


def test_estimate_adds_legs_pauses_scans_and_speed_changes() -> None:
    route = Route(
        id="primary",
        speed="maximum",
        waypoints=(
            wp(0, 0, pause_s=10),
            wp(100, 0, scan=Scan(sweep_deg=360, rate_deg_s=30), speed_mps=1.0),
            wp(100, 50),
        ),
    )
    m = _mission(route, settings=Settings(robot={"max_body_accel_mps2": 0.5}))
    est = estimate_mission(m).routes[0]
    assert est.distance_m == pytest.approx(150.0, abs=0.01)
    # 100 m at 2.0 m/s with 0.5 m/s^2: 50 + 4 s; 50 m at 1.0 m/s: 50 + 2 s
    assert est.drive_time_s == pytest.approx(54.0 + 52.0, abs=0.01)
    assert (est.pause_time_s, est.scan_time_s) == (10.0, 12.0)
    assert est.arrival_times_s[0] == 10.0
    assert estimate_mission(m).total_time_s == pytest.approx(128.0, abs=0.01)
    assert estimate_mission(m).budget_fraction == pytest.approx(128.0 / 3600, abs=1e-5)


def test_names_the_user_sees_and_errors_come_first() -> None:
    m = clean()
    primary = m.routes[0].model_copy(update={"id": "primary-1", "name": "Primary"})
    barn = Obstacle(id="obs-1", name="barn", points=box(50, 0, 10, 10))
    m = m.model_copy(update={"routes": (primary, m.routes[1]), "obstacles": (barn,)})
    m = m.model_copy(update={"settings": Settings(time_budget_s=300)})
    warnings = check_mission(m)
    severities = [w.severity for w in warnings]
    assert severities == sorted(severities, key=lambda s: s != "error") and "warning" in severities
    crossing = next(w for w in warnings if w.code == "crosses_obstacle")
    assert crossing.item == "route 'Primary' (primary-1) waypoint 2"
    assert "obstacle 'barn' (obs-1)" in crossing.message
    assert str(crossing).startswith("error: route 'Primary'")
