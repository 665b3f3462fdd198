"""Files written by other tools' libraries (tests/data/formats/foreign) load as a user expects.

The corpus is written by ``make_corpus.py`` with gpxpy, simplekml and shapely, and in QGC's own
plan layout; each test asserts positions against the generator's constants.
"""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path
from types import ModuleType

import pytest

from weed_core.geo import distance_m
from weed_core.mission.formats import ImportOptions, import_mission

FOREIGN = Path(__file__).resolve().parents[1] / "data" / "formats" / "foreign"


def _corpus() -> ModuleType:
    spec = importlib.util.spec_from_file_location("make_corpus", FOREIGN / "make_corpus.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["make_corpus"] = module
    spec.loader.exec_module(module)
    return module


C = _corpus()


def _load(name: str, options: ImportOptions | None = None):  # type: ignore[no-untyped-def]
    return import_mission((FOREIGN / name).read_bytes(), name, options)


def _changes(result) -> dict[str, list[str]]:  # type: ignore[no-untyped-def]
    out: dict[str, list[str]] = {}
    for change in result.notes:
        out.setdefault(change.where, []).append(f"{change.kind}: {change.message}")
    return out


def test_committed_corpus_is_what_the_generator_writes(tmp_path: Path) -> None:
    for path in C.write_all(tmp_path):
        assert path.read_text() == (FOREIGN / path.name).read_text(), path.name


def test_gpx_far_waypoint_is_kept_as_a_point_of_interest_not_spliced_in() -> None:
    result = _load("gpxpy-far-waypoints.gpx")
    mission = result.mission
    (route,) = mission.routes
    # the track's 5 points, plus the near waypoint (3.3 m off) and the marked scan as stops
    lats = [w.lat for w in route.waypoints]
    assert [p[0] for p in C.ROUTE] == [lat for lat in lats if lat in {p[0] for p in C.ROUTE}]
    (summit,) = mission.points_of_interest
    assert (summit.lat, summit.lon, summit.name) == (C.FAR[0], C.FAR[1], "summit")
    gate = next(w for w in route.waypoints if w.name == "gate")
    assert (gate.lat, gate.lon) == C.NEAR and gate.scan is not None
    look = next(w for w in route.waypoints if w.name == "look")
    assert look.scan is not None  # marked type="scan": a stop whatever its distance
    changes = _changes(result)
    assert "kept as a point of interest" in changes["wpt[0]"][0]
    assert "12.2 km" in changes["wpt[0]"][0]
    assert changes["wpt[1]"][0].startswith("interpreted: scan stop")


def test_kml_multigeometry_keeps_every_line_and_reads_gx_tracks() -> None:
    result = _load("simplekml-multigeometry.kml")
    mission = result.mission
    lines = [r for r in mission.routes if r.id.startswith("ten-lines")]
    assert len(lines) == 10
    for k, route in enumerate(lines):
        lat = C.LAT0 + k * C.STEP
        assert [(w.lat, w.lon) for w in route.waypoints[:1]] == [(lat, C.LON0)]
        assert route.waypoints[-1].lon == pytest.approx(C.LON0 + 2 * C.STEP, abs=1e-12)
    walked = next(r for r in mission.routes if r.id == "walked")
    assert [(w.lat, w.lon) for w in walked.waypoints] == C.ROUTE
    walks = [r for r in mission.routes if r.id.startswith("two-walks")]
    assert len(walks) == 2
    assert walks[1].waypoints[0].lon == pytest.approx(C.LON0 + 0.02, abs=1e-12)
    assert walks[1].waypoints[-1].lat == pytest.approx(C.LAT0 + 2 * C.STEP, abs=1e-12)
    (pond,) = mission.obstacles
    assert [(p.lat, p.lon) for p in pond.points] == C.RECTANGLE
    (far,) = mission.points_of_interest
    assert (far.lat, far.lon) == C.FAR
    assert mission.primary.waypoints[1].scan is not None  # the near pin, 2.2 m off line 0
    assert "LineString (10 of them)" in _changes(result)["Placemark[0]"][0]


def test_kml_polygons_can_be_taken_as_nogo_areas() -> None:
    mission = _load("simplekml-multigeometry.kml", ImportOptions(polygons="nogo")).mission
    assert not mission.obstacles
    assert [(p.lat, p.lon) for p in mission.nogo[0].points] == C.RECTANGLE


def test_qgc_rover_plan_default_speeds_are_clamped_with_notes_not_refused() -> None:
    result = _load("qgc-rover-default-speeds.plan")
    mission = result.mission
    route = mission.primary
    assert mission.origin.lat == C.HOME[0] and mission.origin.lon == C.HOME[1]
    assert [(w.lat, w.lon) for w in route.waypoints] == C.ROUTE[:4]
    assert route.speed == "maximum"  # cruiseSpeed 15 clamped to the robot's 2 m/s
    assert route.waypoints[0].speed_mps == 2.0  # the DO_CHANGE_SPEED of 15 m/s, clamped
    assert route.waypoints[3].pause_s == 20
    changes = _changes(result)
    assert "speed 15 m/s is above the robot's 2 m/s maximum" in changes["mission.cruiseSpeed"][0]
    assert changes["mission.items[1].params[1]"][0].startswith("changed: speed 15 m/s")
    assert changes["mission.hoverSpeed"][0].startswith("dropped:")
    assert "36-sided polygon" in changes["geoFence.circles[0]"][0]
    assert any("altitudes" in text for text in changes[""])
    (exclusion,) = mission.nogo
    assert [(p.lat, p.lon) for p in exclusion.points] == C.RECTANGLE
    assert mission.geofence is not None and len(mission.geofence.points) == 36
    assert distance_m(C.LAT0 + 0.002, C.LON0, *_latlon(mission.geofence.points[0])) == (
        pytest.approx(800, abs=0.01)
    )
    assert [(p.lat, p.lon) for p in mission.rally_points] == [(C.LAT0, C.LON0 + 0.001)]


def _latlon(point) -> tuple[float, float]:  # type: ignore[no-untyped-def]
    return point.lat, point.lon


def test_px4_copter_plan_loads_as_a_ground_route_saying_what_it_skipped() -> None:
    result = _load("qgc-px4-copter.plan")
    assert [(w.lat, w.lon) for w in result.mission.primary.waypoints] == C.ROUTE
    changes = _changes(result)
    assert "TAKEOFF ignored" in changes["mission.items[0]"][0]
    assert "LAND ignored" in changes["mission.items[6]"][0]
    assert "not a ground rover" in changes["mission.vehicleType"][0]
    assert "written back as 3" in changes["mission.firmwareType"][0]


def test_qgc_older_item_layouts_load() -> None:
    result = _load("qgc-legacy-layouts.plan")
    route = result.mission.primary
    assert [(w.lat, w.lon) for w in route.waypoints] == C.ROUTE[:4]
    assert route.waypoints[3].pause_s == 5  # param1 of the param1..param4 layout
    assert (result.mission.origin.lat, result.mission.origin.lon) == C.HOME


def test_plan_problems_name_the_plan_field_in_qgc_words() -> None:
    doc = json.loads((FOREIGN / "qgc-rover-default-speeds.plan").read_text())
    doc["mission"]["items"][2]["params"][0] = 1e6  # a hold of 11 days
    with pytest.raises(Exception) as info:
        import_mission(json.dumps(doc).encode(), "long.plan")
    text = str(info.value)
    assert text.startswith("long.plan: mission.items[2]: params[0]: hold time")
    for internal in ("literal[", "constrained-float", "routes[0]", "pause_s"):
        assert internal not in text


def test_plan_geofence_problem_is_named_by_its_plan_location() -> None:
    doc = json.loads((FOREIGN / "qgc-rover-default-speeds.plan").read_text())
    bow = [
        [C.LAT0, C.LON0],
        [C.LAT0 + 0.001, C.LON0 + 0.001],
        [C.LAT0, C.LON0 + 0.001],
        [C.LAT0 + 0.001, C.LON0],
    ]
    doc["geoFence"]["polygons"][0]["polygon"] = bow
    with pytest.raises(Exception) as info:
        import_mission(json.dumps(doc).encode(), "bow.plan")
    assert str(info.value).startswith("bow.plan: geoFence.polygons[0]: polygon: polygon is not")


def test_wpl_with_space_separated_fields_loads() -> None:
    result = _load("ardupilot-spaces.waypoints")
    mission = result.mission
    assert (mission.origin.lat, mission.origin.lon) == C.HOME
    assert [(w.lat, w.lon) for w in mission.primary.waypoints] == C.ROUTE
    assert mission.primary.speed == 1.5


def test_geojson_feature_with_numeric_id_3d_positions_and_foreign_properties() -> None:
    result = _load("feature-numeric-id.geojson")
    (route,) = result.mission.routes
    assert route.id == "42" and route.name == "ridge walk"
    assert [(w.lat, w.lon) for w in route.waypoints] == C.ROUTE
    assert route.properties == {"stroke": "#ff0000", "stroke-width": 3}
    assert "dropped: altitudes (third position values)" in _changes(result)[""][0]


def test_geojson_bare_geometry_and_geometry_collection() -> None:
    bare = _load("bare-linestring.geojson").mission
    assert [(w.lat, w.lon) for w in bare.primary.waypoints] == C.ROUTE
    result = _load("geometry-collection.geojson")
    mission = result.mission
    assert [(w.lat, w.lon) for w in mission.primary.waypoints] == C.ROUTE
    got = [v for p in mission.obstacles[0].points for v in (p.lat, p.lon)]
    assert got == pytest.approx([v for p in C.RECTANGLE for v in p], abs=1e-12)
    assert [(p.lat, p.lon) for p in mission.points_of_interest] == [C.FAR]
    assert set(_changes(result)) == {"geometries[0]", "geometries[1]", "geometries[2]"}


def test_geojson_multi_geometries_split_and_foreign_properties_travel_back() -> None:
    result = _load("multi-collection.geojson", ImportOptions(polygons="nogo"))
    mission = result.mission
    assert [r.id for r in mission.routes] == ["tracks-1", "tracks-2"]
    assert [(w.lat, w.lon) for w in mission.routes[1].waypoints] == C.ROUTE[2:]
    assert mission.routes[0].properties == {"highway": "track", "surface": "gravel"}
    assert [a.id for a in mission.nogo] == ["7-1", "7-2"] and not mission.obstacles
    assert mission.nogo[0].properties["source"] == {"survey": 2021, "by": ["a", "b"]}
    near = [w for w in mission.primary.waypoints if (w.lat, w.lon) == C.NEAR]
    assert len(near) == 1 and near[0].scan is not None
    assert [(p.lat, p.lon) for p in mission.points_of_interest] == [C.FAR]
    assert mission.points_of_interest[0].properties == {"amenity": "bench"}
    changes = _changes(result)
    assert "no-go area" in changes["features[1].geometry.coordinates[0]"][0]
    # written back: GeoJSON export carries the foreign properties beside ours
    from weed_core.mission.formats import read_mission, write_mission

    out = write_mission(mission, "geojson")
    doc = json.loads(out.data)
    route_props = doc["features"][0]["properties"]
    assert route_props["highway"] == "track" and route_props["role"] == "route"
    assert read_mission(out.data, "back.geojson") == mission
