"""Native JSON and GeoJSON keep every part of the model; v0 files migrate on read."""

from __future__ import annotations

import itertools
import json

from mission_samples import rich_mission

from weed_core.mission.formats import FORMATS, read_mission, write_mission


def test_native_json_round_trip_is_exact() -> None:
    mission = rich_mission()
    out = write_mission(mission, "json")
    assert out.extension == ".mission.json" and out.dropped == []
    assert read_mission(out.data, "x.mission.json") == mission


def test_geojson_round_trip_is_exact() -> None:
    mission = rich_mission()
    out = write_mission(mission, "geojson")
    assert out.media_type == "application/geo+json" and out.dropped == []
    assert read_mission(out.data, "x.geojson") == mission


def test_geojson_uses_design_roles_in_lon_lat_order() -> None:
    mission = rich_mission()
    doc = json.loads(write_mission(mission, "geojson").data)
    by_role: dict[str, list[dict[str, object]]] = {}
    for f in doc["features"]:
        by_role.setdefault(f["properties"]["role"], []).append(f)
    routes = by_role["route"]
    assert [r["properties"]["priority"] for r in routes] == [0, 1, 2]
    assert routes[0]["properties"]["name"] == "Main road"
    assert all(r["geometry"]["type"] == "LineString" for r in routes)
    first = mission.primary.waypoints[0]
    assert routes[0]["geometry"]["coordinates"][0] == [first.lon, first.lat]
    assert len(by_role["scan"]) == 2 and by_role["scan"][0]["geometry"]["type"] == "Point"
    assert {f["geometry"]["type"] for f in by_role["obstacle"]} == {"Polygon", "LineString"}
    assert by_role["nogo"][0]["geometry"]["type"] == "Polygon"
    assert by_role["geofence"][0]["geometry"]["type"] == "Polygon"
    assert by_role["target"][0]["properties"]["kind"] == "technical"
    for f in by_role["obstacle"] + by_role["nogo"]:
        if f["geometry"]["type"] == "Polygon":
            ring = f["geometry"]["coordinates"][0]
            assert ring[0] == ring[-1]
            area2 = sum(a[0] * b[1] - b[0] * a[1] for a, b in itertools.pairwise(ring))
            assert area2 > 0, "RFC 7946: exterior rings counter-clockwise"


def test_foreign_geojson_without_roles_loads() -> None:
    doc = {
        "type": "FeatureCollection",
        "features": [
            {
                "type": "Feature",
                "properties": None,
                "geometry": {
                    "type": "LineString",
                    "coordinates": [[-2.03, 51.18], [-2.029, 51.18]],
                },
            },
            {
                "type": "Feature",
                "properties": {},
                "geometry": {
                    "type": "Polygon",
                    "coordinates": [
                        [[-2.03, 51.181], [-2.029, 51.181], [-2.029, 51.182], [-2.03, 51.181]]
                    ],
                },
            },
            {
                "type": "Feature",
                "properties": {"role": "scan"},
                "geometry": {"type": "Point", "coordinates": [-2.0295, 51.18]},
            },
        ],
    }
    doc["features"].append(
        {
            "type": "Feature",
            "properties": {"role": "nogo", "id": "marsh"},
            "geometry": {
                "type": "MultiPolygon",
                "coordinates": [
                    [[[-2.031, 51.179], [-2.0305, 51.179], [-2.0305, 51.1795], [-2.031, 51.179]]],
                    [[[-2.028, 51.179], [-2.0275, 51.179], [-2.0275, 51.1795], [-2.028, 51.179]]],
                ],
            },
        }
    )
    doc["features"].append(
        {
            "type": "Feature",
            "properties": {},
            "geometry": {"type": "Point", "coordinates": [-2.029, 51.1802]},
        }
    )
    mission = read_mission(json.dumps(doc).encode(), "foreign.geojson")
    assert [a.id for a in mission.nogo] == ["marsh-1", "marsh-2"]
    # a Point without a role 22 m off the route is kept as a point of interest, not spliced in
    assert len(mission.primary.waypoints) == 3
    (poi,) = mission.points_of_interest
    assert (poi.lat, poi.lon) == (51.1802, -2.029)
    assert len(mission.obstacles) == 1 and len(mission.obstacles[0].points) == 3
    assert mission.origin.lat == 51.18


def test_v0_draft_migrates_to_current_model() -> None:
    v0 = {
        "format": "weed-mission",
        "version": 0,
        "name": "old",
        "home": [51.18, -2.03],
        "routes": [
            {"name": "main road", "speed": 1.0, "points": [[51.18, -2.03], [51.181, -2.03, 4.0]]}
        ],
        "scan_points": [
            {"lat": 51.181, "lon": -2.03, "sweep_deg": 360},
            {"lat": 51.1805, "lon": -2.03},
        ],
        "obstacles": [
            {
                "type": "house",
                "polygon": [[51.1802, -2.0302], [51.1802, -2.0301], [51.1803, -2.0301]],
            }
        ],
        "nogo": [[[51.1804, -2.0302], [51.1804, -2.0301], [51.1805, -2.0301]]],
        "time_budget_s": 1200,
    }
    mission = read_mission(json.dumps(v0).encode(), "old.mission.json")
    assert mission.version == 1
    assert mission.primary.id == "main-road" and mission.primary.speed == 1.0
    assert [w.pause_s for w in mission.primary.waypoints] == [0.0, 0.0, 4.0]
    assert mission.primary.waypoints[2].scan is not None  # on the existing waypoint
    assert mission.primary.waypoints[1].lat == 51.1805  # inserted into the leg
    assert mission.obstacles[0].kind == "building"
    assert mission.nogo[0].id == "nogo-0"
    assert mission.settings.time_budget_s == 1200


def test_newer_version_is_refused_clearly() -> None:
    doc = {"version": 7, "origin": {"lat": 0, "lon": 0}, "routes": []}
    try:
        read_mission(json.dumps(doc).encode(), "new.mission.json")
    except Exception as exc:
        assert "new.mission.json: mission: version: version 7 is newer" in str(exc)
    else:
        raise AssertionError("a newer version must be refused")


def test_every_format_has_a_writer_and_extension() -> None:
    for name, fmt in FORMATS.items():
        assert fmt.extensions[0].startswith("."), name
