"""Files holding only points or only areas load alike in every format, as the user chooses.

The files are other tools' test data (``tests/data/formats/sourced``): togeojson's ``wpt.gpx``
and its own GeoJSON conversion ``wpt.gpx.geojson``, QGC's ``PolygonGood.kml``, togeojson's
``polygon.kml.geojson``. Expected positions are read from the files with the standard library.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from cli_run import weed

from weed_core.mission.errors import MissionError
from weed_core.mission.formats import ImportOptions, import_mission, load_mission
from weed_core.mission.formats.merge import merge_import

SOURCED = Path(__file__).resolve().parents[1] / "data" / "formats" / "sourced"
EXAMPLE = Path(__file__).resolve().parents[2] / "missions" / "mod-finale.mission.json"


def _load(name: str, **options: str):  # type: ignore[no-untyped-def]
    return import_mission((SOURCED / name).read_bytes(), name, ImportOptions(**options))  # type: ignore[arg-type]


def _gpx_waypoints() -> list[tuple[float, float]]:
    root = ET.parse(SOURCED / "togeojson/wpt.gpx").getroot()
    return [
        (float(w.attrib["lat"]), float(w.attrib["lon"]))
        for w in root.iter()
        if w.tag.rsplit("}", 1)[-1] == "wpt"
    ]


def _geojson_points() -> list[tuple[float, float]]:
    doc = json.loads((SOURCED / "togeojson/wpt.gpx.geojson").read_text())
    return [
        (f["geometry"]["coordinates"][1], f["geometry"]["coordinates"][0]) for f in doc["features"]
    ]


def _kml_ring() -> list[tuple[float, float]]:
    ns = {"k": "http://www.opengis.net/kml/2.2"}
    node = ET.parse(SOURCED / "qgroundcontrol/PolygonGood.kml").find(".//k:coordinates", ns)
    assert node is not None and node.text
    pairs = [tuple(map(float, t.split(",")[:2])) for t in node.text.split()]
    return [(lat, lon) for lon, lat in pairs][:-1]  # the ring is written closed


def test_waypoints_only_gpx_and_its_geojson_conversion_give_the_same_route() -> None:
    expected = _gpx_waypoints()
    assert len(expected) == 40 and _geojson_points() == expected
    for name in ("togeojson/wpt.gpx", "togeojson/wpt.gpx.geojson"):
        result = _load(name)
        (route,) = result.mission.routes
        assert [(w.lat, w.lon) for w in route.waypoints] == expected, name
        assert not result.mission.points_of_interest
        assert "form the route, in file order" in result.notes[-1].message


def test_waypoints_only_files_become_points_of_interest_when_chosen() -> None:
    expected = _gpx_waypoints()
    for name in ("togeojson/wpt.gpx", "togeojson/wpt.gpx.geojson"):
        result = _load(name, points="poi")
        mission = result.mission
        assert [(p.lat, p.lon) for p in mission.points_of_interest] == expected, name
        (placeholder,) = mission.routes
        assert placeholder.id == "placeholder" and len(placeholder.waypoints) == 1
        lats, lons = zip(*expected, strict=True)
        centre = ((min(lats) + max(lats)) / 2, (min(lons) + max(lons)) / 2)
        assert (placeholder.waypoints[0].lat, placeholder.waypoints[0].lon) == pytest.approx(centre)
        messages = [c.message for c in result.notes]
        assert any(
            "40 waypoints kept as points of interest" in m or "40 Points kept" in m
            for m in messages
        )
        assert any(
            m.startswith("the file holds no route: a one-waypoint placeholder") for m in messages
        )


@pytest.mark.parametrize("role", ["obstacle", "nogo", "geofence"])
def test_polygon_only_kml_becomes_what_the_user_chose(role: str) -> None:
    result = _load("qgroundcontrol/PolygonGood.kml", polygons=role)
    mission = result.mission
    areas = {
        "obstacle": list(mission.obstacles),
        "nogo": list(mission.nogo),
        "geofence": [mission.geofence] if mission.geofence else [],
    }
    assert [len(areas[k]) for k in ("obstacle", "nogo", "geofence")] == [
        int(k == role) for k in ("obstacle", "nogo", "geofence")
    ]
    assert [(p.lat, p.lon) for p in areas[role][0].points] == _kml_ring()
    assert mission.primary.id == "placeholder"


def test_polygon_only_geojson_as_a_geofence_keeps_its_name_as_a_foreign_property() -> None:
    result = _load("togeojson/polygon.kml.geojson", polygons="geofence")
    fence = result.mission.geofence
    assert fence is not None and fence.properties["name"] == "hollow box"
    doc = json.loads((SOURCED / "togeojson/polygon.kml.geojson").read_text())
    outer = doc["features"][0]["geometry"]["coordinates"][0][:-1]
    assert [(p.lat, p.lon) for p in fence.points] == [(lat, lon) for lon, lat, _ in outer]


def test_polygon_only_file_merges_into_a_mission_without_its_placeholder() -> None:
    base = load_mission(EXAMPLE)
    result = _load("qgroundcontrol/PolygonGood.kml", polygons="nogo")
    merged = merge_import(base, result, "PolygonGood.kml")
    mission = merged.mission
    assert [r.id for r in mission.routes] == [r.id for r in base.routes]
    assert mission.nogo[: len(base.nogo)] == base.nogo
    (added,) = mission.nogo[len(base.nogo) :]
    assert [(p.lat, p.lon) for p in added.points] == _kml_ring()
    assert mission.origin == base.origin and mission.name == base.name
    messages = [c.message for c in merged.notes]
    assert f"merged into mission {base.name!r}: 1 no-go area(s)" in messages
    assert not any("placeholder" in m for m in messages)


def test_merge_renames_clashing_ids_and_replaces_the_geofence_saying_so() -> None:
    base = load_mission(EXAMPLE)
    result = _load("qgroundcontrol/PolygonGood.kml", polygons="geofence")
    twice = merge_import(merge_import(base, result, "a.kml").mission, result, "a.kml")
    assert twice.mission.geofence is not None
    assert [(p.lat, p.lon) for p in twice.mission.geofence.points] == _kml_ring()
    assert any("replaces the mission's" in c.message for c in twice.notes)
    pois = _load("togeojson/wpt.gpx", points="poi")
    again = merge_import(merge_import(base, pois, "w.gpx").mission, pois, "w.gpx")
    ids = [p.id for p in again.mission.points_of_interest]
    assert len(ids) == 80 and len(set(ids)) == 80
    assert any("merged as" in c.message for c in again.notes)


def test_merge_past_a_limit_is_refused_naming_it() -> None:
    base = load_mission(EXAMPLE)
    lines = {
        "type": "FeatureCollection",
        "features": [
            {
                "type": "Feature",
                "properties": {},
                "geometry": {
                    "type": "LineString",
                    "coordinates": [[-2.03, 51.18], [-2.03, 51.181]],
                },
            }
        ]
        * 31,
    }
    result = import_mission(json.dumps(lines).encode(), "lines.geojson")
    with pytest.raises(MissionError) as info:
        merge_import(base, result, "lines.geojson")
    assert "at most 32 are allowed" in str(info.value)


def test_cli_points_and_polygons_options(tmp_path: Path) -> None:
    run = weed("validate", "--points", "poi", SOURCED / "togeojson/wpt.gpx")
    assert run.returncode == 0, run.stderr
    assert "40 points of interest" in run.stdout
    out = tmp_path / "fence.mission.json"
    run = weed("convert", "--polygons", "geofence", SOURCED / "qgroundcontrol/PolygonGood.kml", out)
    assert run.returncode == 0, run.stderr
    fence = json.loads(out.read_text())["geofence"]
    assert [(p["lat"], p["lon"]) for p in fence["points"]] == _kml_ring()


def test_cli_convert_merges_a_polygon_file_into_a_mission(tmp_path: Path) -> None:
    out = tmp_path / "merged.mission.json"
    polygon = SOURCED / "qgroundcontrol/PolygonGood.kml"
    run = weed("convert", "--polygons", "nogo", "--into", EXAMPLE, polygon, out)
    assert run.returncode == 0, run.stderr
    assert "merged into mission" in run.stderr and "placeholder" not in run.stderr
    merged, base = load_mission(out), load_mission(EXAMPLE)
    assert merged.routes == base.routes and merged.origin == base.origin
    assert [(p.lat, p.lon) for p in merged.nogo[-1].points] == _kml_ring()
    assert merged.nogo[:-1] == base.nogo


def test_fence_only_plan_keeps_its_fences_with_a_placeholder_route() -> None:
    # QGC's Fence tab saves a plan without mission items; the corpus rover plan, emptied so.
    foreign = SOURCED.parent / "foreign" / "qgc-rover-default-speeds.plan"
    doc = json.loads(foreign.read_text())
    doc["mission"]["items"] = []
    result = import_mission(json.dumps(doc).encode(), "fence.plan")
    mission = result.mission
    (exclusion,) = mission.nogo
    assert [(p.lat, p.lon) for p in exclusion.points] == [
        tuple(p) for p in doc["geoFence"]["polygons"][0]["polygon"]
    ]
    assert mission.geofence is not None and len(mission.geofence.points) == 36
    home = doc["mission"]["plannedHomePosition"]
    assert (mission.origin.lat, mission.origin.lon) == (home[0], home[1])
    assert mission.primary.id == "placeholder"
    assert any("placeholder route" in c.message for c in result.notes)
    doc["geoFence"] = {"version": 2, "polygons": [], "circles": []}
    with pytest.raises(MissionError, match="no waypoint"):
        import_mission(json.dumps(doc).encode(), "empty.plan")
