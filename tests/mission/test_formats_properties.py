"""Hypothesis: any valid mission survives native JSON and GeoJSON exactly, and the lossy
formats keep the primary route's positions."""

from __future__ import annotations

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from weed_core.mission.formats import read_mission, write_mission
from weed_core.mission.model import (
    HeadingAlongTrack,
    HeadingHold,
    HeadingLookAt,
    HeadingPan,
    HeadingSpin,
    LatLon,
    Mission,
    NoGoArea,
    Obstacle,
    Route,
    Scan,
    Target,
    Waypoint,
    World,
)

lat = st.floats(51.0, 51.3, allow_nan=False)
lon = st.floats(-2.2, -1.9, allow_nan=False)
heading = st.one_of(
    st.none(),
    st.builds(HeadingAlongTrack, offset_deg=st.floats(-180, 180)),
    st.builds(HeadingHold, heading_deg=st.floats(0, 359.9)),
    st.builds(HeadingLookAt, lat=lat, lon=lon),
    st.builds(HeadingPan, amplitude_deg=st.floats(1, 180), period_s=st.floats(0.5, 60)),
    st.builds(HeadingSpin, rate_deg_s=st.floats(-360, 360)),
)
scan = st.one_of(
    st.none(),
    st.builds(
        Scan,
        sweep_deg=st.floats(1, 360),
        center_deg=st.one_of(st.none(), st.floats(0, 359.9)),
        rate_deg_s=st.floats(1, 360),
    ),
)
waypoint = st.builds(
    Waypoint,
    lat=lat,
    lon=lon,
    name=st.text(max_size=8),
    pause_s=st.floats(0, 100),
    heading=heading,
    speed_mps=st.one_of(st.none(), st.floats(0.1, 10)),
    scan=scan,
)


@st.composite
def rectangle(draw: st.DrawFn) -> tuple[LatLon, ...]:
    la, lo = draw(lat), draw(lon)
    dla, dlo = draw(st.floats(1e-5, 1e-3)), draw(st.floats(1e-5, 1e-3))
    corners = [(la, lo), (la, lo + dlo), (la + dla, lo + dlo), (la + dla, lo)]
    if draw(st.booleans()):
        corners.reverse()
    return tuple(LatLon(lat=a, lon=b) for a, b in corners)


@st.composite
def missions(draw: st.DrawFn) -> Mission:
    n_routes = draw(st.integers(1, 3))
    routes = tuple(
        Route(
            id=f"r{i}",
            name=draw(st.text(max_size=8)),
            speed=draw(st.one_of(st.sampled_from(["conservative", "maximum"]), st.floats(0.1, 10))),
            waypoints=tuple(draw(st.lists(waypoint, min_size=1, max_size=5))),
        )
        for i in range(n_routes)
    )
    obstacles = tuple(
        Obstacle(id=f"o{i}", kind="building", points=draw(rectangle()))
        for i in range(draw(st.integers(0, 2)))
    )
    nogo = tuple(
        NoGoArea(id=f"n{i}", points=draw(rectangle())) for i in range(draw(st.integers(0, 2)))
    )
    targets = tuple(
        Target(id=f"t{i}", kind="ied", lat=draw(lat), lon=draw(lon))
        for i in range(draw(st.integers(0, 2)))
    )
    return Mission(
        name=draw(st.text(max_size=12)),
        origin=LatLon(lat=draw(lat), lon=draw(lon)),
        routes=routes,
        obstacles=obstacles,
        nogo=nogo,
        world=World(targets=targets),
    )


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(missions())
def test_native_and_geojson_are_lossless_for_any_mission(mission: Mission) -> None:
    for fmt in ("json", "geojson"):
        out = write_mission(mission, fmt)
        assert read_mission(out.data, f"m{out.extension}") == mission


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(missions())
def test_lossy_formats_keep_primary_positions(mission: Mission) -> None:
    want = [(w.lat, w.lon) for w in mission.primary.waypoints]
    for fmt in ("plan", "waypoints", "gpx", "kml", "kmz"):
        out = write_mission(mission, fmt)
        back = read_mission(out.data, f"m{out.extension}")
        assert [(w.lat, w.lon) for w in back.primary.waypoints] == want, fmt
