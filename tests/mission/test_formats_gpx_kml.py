"""GPX (gpxpy) and KML/KMZ (defusedxml): fixtures in, round trips out."""

from __future__ import annotations

from pathlib import Path

import pytest
from mission_samples import rich_mission

from weed_core.mission.errors import MissionError
from weed_core.mission.formats import import_mission, read_mission, write_mission

DATA = Path(__file__).parents[1] / "data" / "formats"


def test_gpx_routes_tracks_and_waypoints() -> None:
    result = import_mission((DATA / "walk.gpx").read_bytes(), "walk.gpx")
    mission = result.mission
    assert [r.id for r in mission.routes] == ["primary", "recorded-walk"]
    primary = mission.primary
    assert primary.name == "Road to the gate"
    # "look-left" sits between the first two route points: inserted into that leg
    assert [w.name for w in primary.waypoints] == ["start", "look-left", "", "gate"]
    assert primary.waypoints[1].scan is not None
    gate = primary.waypoints[3].scan  # on an existing point: the point scans
    assert gate is not None and (gate.sweep_deg, gate.rate_deg_s) == (180, 20)
    # the dense walk (91 points, an L) is simplified to its corners
    walk = mission.routes[1]
    assert len(walk.waypoints) == 3
    assert any("simplified from 91 to 3" in str(n) for n in result.notes)


def test_gpx_round_trip_keeps_routes_and_scans() -> None:
    mission = rich_mission()
    out = write_mission(mission, "gpx")
    back = read_mission(out.data, "x.gpx")
    assert [r.id for r in back.routes] == [r.id for r in mission.routes]
    for a, b in zip(back.primary.waypoints, mission.primary.waypoints, strict=True):
        assert abs(a.lat - b.lat) < 1e-7 and abs(a.lon - b.lon) < 1e-7
        assert (a.scan is None) == (b.scan is None)
    assert back.primary.waypoints[2].scan == mission.primary.waypoints[2].scan
    assert any("pauses" in str(d) for d in out.dropped)


def test_kml_fixture_line_point_polygon() -> None:
    result = import_mission((DATA / "field.kml").read_bytes(), "field.kml")
    mission = result.mission
    assert mission.name == "Field sketch"
    route = mission.primary
    assert route.name == "Along the hedge"
    assert [(w.lat, w.lon) for w in route.waypoints] == [
        (51.18, -2.03),
        (51.18002, -2.0295),
        (51.18, -2.029),
        (51.181, -2.029),
    ]
    assert route.waypoints[1].scan is not None and route.waypoints[1].name == "Check the barn"
    (barn,) = mission.obstacles
    assert barn.name == "Barn" and len(barn.points) == 4
    assert any("dropped: holes" in str(n) for n in result.notes)


def test_kml_and_kmz_round_trip_keep_routes_areas_and_world() -> None:
    mission = rich_mission()
    for fmt in ("kml", "kmz"):
        out = write_mission(mission, fmt)
        back = read_mission(out.data, f"x{out.extension}")
        assert [r.id for r in back.routes] == [r.id for r in mission.routes]
        assert [(w.lat, w.lon) for w in back.primary.waypoints] == [
            (w.lat, w.lon) for w in mission.primary.waypoints
        ]
        assert back.obstacles == mission.obstacles
        assert back.nogo == mission.nogo
        assert back.geofence == mission.geofence
        assert back.world == mission.world
        assert back.primary.waypoints[2].scan == mission.primary.waypoints[2].scan
        assert any("rally" in str(d) for d in out.dropped)


def test_kmz_is_detected_by_content_without_extension() -> None:
    out = write_mission(rich_mission(), "kmz")
    assert import_mission(out.data, "upload.bin").format == "kmz"


def test_kml_coordinate_out_of_range_names_the_placemark() -> None:
    text = (DATA / "field.kml").read_text().replace("-2.0295,51.18002", "-2.0295,97.5", 1)
    try:
        read_mission(text.encode(), "far.kml")
    except MissionError as exc:
        assert str(exc) == "far.kml: Placemark[1]: coordinates[0]: latitude 97.5 is outside -90..90"
    else:
        raise AssertionError("an out-of-range latitude must be refused")


@pytest.mark.parametrize(
    ("fixture", "good", "bad", "expected"),
    [
        (
            "field.kml",
            "-2.0290,51.1800,0",
            "-2.0290;51.1800,0",
            "Placemark[0]: coordinates[1]: expected lon,lat[,alt], got '-2.0290;51.1800,0'",
        ),
        (
            "foreign/simplekml-multigeometry.kml",
            "-2.029 51.181 100.0",
            "-2.029 north 100.0",
            "Placemark[1]: gx:coord[1]: expected lon lat alt, got '-2.029 north 100.0'",
        ),
    ],
    ids=["LineString", "gx:Track"],
)
def test_kml_unreadable_coordinate_names_the_placemark_and_the_tuple(
    fixture: str, good: str, bad: str, expected: str
) -> None:
    text = (DATA / fixture).read_text()
    assert good in text
    with pytest.raises(MissionError) as caught:
        read_mission(text.replace(good, bad, 1).encode(), "bad.kml")
    assert str(caught.value) == f"bad.kml: {expected}"
