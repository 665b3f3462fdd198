"""Small missions built in code for the mission tests (near Copehill Down)."""

from __future__ import annotations

from weed_core.geo import destination
from weed_core.mission.model import (
    Geofence,
    Hazard,
    HeadingHold,
    HeadingLookAt,
    LatLon,
    Mission,
    NoGoArea,
    Obstacle,
    Route,
    Scan,
    Settings,
    Target,
    Waypoint,
    World,
)

ORIGIN = (51.18, -2.03)


def at(east_m: float, north_m: float) -> tuple[float, float]:
    """Return (lat, lon) of a point east/north of the origin (metres, small offsets)."""
    lat, lon = destination(ORIGIN[0], ORIGIN[1], 0.0, north_m)
    return destination(lat, lon, 90.0, east_m)


def ll(east_m: float, north_m: float) -> LatLon:
    lat, lon = at(east_m, north_m)
    return LatLon(lat=lat, lon=lon)


def wp(east_m: float, north_m: float, **kwargs: object) -> Waypoint:
    lat, lon = at(east_m, north_m)
    return Waypoint(lat=lat, lon=lon, **kwargs)  # type: ignore[arg-type]


def box(cx: float, cy: float, w: float, h: float) -> tuple[LatLon, ...]:
    return (
        ll(cx - w / 2, cy - h / 2),
        ll(cx + w / 2, cy - h / 2),
        ll(cx + w / 2, cy + h / 2),
        ll(cx - w / 2, cy + h / 2),
    )


def rich_mission() -> Mission:
    """A mission using every part of the model, for round trips."""
    primary = Route(
        id="primary",
        name="Main road",
        speed="maximum",
        waypoints=(
            wp(0, 0, name="start"),
            wp(100, 0, pause_s=5.0, heading=HeadingHold(heading_deg=45.0)),
            wp(200, 10, scan=Scan(sweep_deg=180, center_deg=90, rate_deg_s=20, frame_step_deg=10)),
            wp(300, 10, speed_mps=1.2, heading=HeadingLookAt(lat=51.181, lon=-2.029)),
        ),
    )
    backup = Route(id="backup-a", name="", speed=1.5, waypoints=(wp(100, 0), wp(150, 80)))
    single = Route(id="backup-b", waypoints=(wp(150, 80, scan=Scan()),))
    return Mission(
        name="rich",
        description="every part of the model",
        origin=LatLon(lat=ORIGIN[0], lon=ORIGIN[1]),
        routes=(primary, backup, single),
        obstacles=(
            Obstacle(id="house", kind="building", points=box(50, 30, 10, 8), height_m=6),
            # clockwise on purpose: GeoJSON must restore the order exactly
            Obstacle(id="shed", kind="building", points=tuple(reversed(box(80, -30, 5, 5)))),
            Obstacle(
                id="wall", kind="wall", shape="line", points=(ll(0, 50), ll(40, 50)), width_m=0.5
            ),
        ),
        nogo=(NoGoArea(id="pond", name="Pond", points=box(250, 60, 20, 20)),),
        geofence=Geofence(points=box(150, 0, 500, 300)),
        world=World(
            obstacles=(
                Obstacle(id="fence", kind="fence", shape="line", points=(ll(150, -5), ll(150, 25))),
            ),
            hazards=(Hazard(id="bank", points=box(260, -40, 20, 10)),),
            targets=(
                Target(
                    id="truck", kind="technical", lat=at(220, 30)[0], lon=at(220, 30)[1], size_m=5
                ),
            ),
        ),
        settings=Settings(time_budget_s=1800, robot={"gps": {"sigma_m": 1.0}}),
        rally_points=(ll(0, -20),),
    )
