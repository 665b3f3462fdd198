"""One change list across validate, info and convert; the origin leg; one-point KML routes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import simplekml
from cli_run import weed

from weed_core.mission.estimate import estimate_mission
from weed_core.mission.formats import read_mission, write_mission
from weed_core.mission.formats._xml import local, parse_xml
from weed_core.mission.model import Mission
from weed_core.sim import run

FOREIGN = Path(__file__).parents[1] / "data" / "formats" / "foreign"
PLAN = FOREIGN / "qgc-rover-default-speeds.plan"


def test_validate_info_and_convert_print_the_same_import_changes(tmp_path: Path) -> None:
    validate = weed("validate", PLAN)
    assert validate.returncode == 0, validate.stdout
    lines = validate.stdout.splitlines()
    assert lines[0].startswith(f"{PLAN}: ok (plan, 1 routes, 4 waypoints, 6 changes on import)")
    changes = [line.removeprefix(f"{PLAN}: ") for line in lines[1:]]
    clamped = "speed 15 m/s is above the robot's 2 m/s maximum; clamped to 2 m/s"
    assert f"mission.cruiseSpeed: changed: {clamped}" in changes
    info = weed("info", PLAN)
    assert info.returncode == 0
    assert [c for c in changes if f"  {c}" in info.stdout.splitlines()] == changes
    info_json = json.loads(weed("info", PLAN, "--json").stdout)
    as_text = [
        (f"{c['where']}: " if c["where"] else "") + f"{c['kind']}: {c['message']}"
        for c in info_json["changes"]
    ]
    assert as_text == changes
    out = tmp_path / "rover.kml"
    convert = weed("convert", PLAN, out)
    assert convert.returncode == 0
    err = convert.stderr.splitlines()
    assert [line.removeprefix(f"{PLAN}: ") for line in err if line.startswith(str(PLAN))] == changes
    assert f"{out}: dropped: rally points" in err


def test_info_polygons_option_makes_foreign_polygons_nogo_areas() -> None:
    name = FOREIGN / "geometry-collection.geojson"
    default = json.loads(weed("info", name, "--json").stdout)
    nogo = json.loads(weed("info", name, "--json", "--polygons", "nogo").stdout)
    assert "known obstacle" in default["changes"][1]["message"]
    assert "no-go area" in nogo["changes"][1]["message"]
    assert default["points_of_interest"] == nogo["points_of_interest"] == 1


def _mission_far_from_home() -> Mission:
    # home 150 m south of the first waypoint, then a 100 m leg north
    return Mission.model_validate(
        {
            "origin": {"lat": 51.18, "lon": -2.03},
            "routes": [
                {
                    "id": "p",
                    "waypoints": [
                        {"lat": 51.18 + 150 / 111_250, "lon": -2.03},
                        {"lat": 51.18 + 250 / 111_250, "lon": -2.03},
                    ],
                }
            ],
            "settings": {"perfect_sensing": True},
        }
    )


def test_estimate_includes_the_drive_from_home_like_the_simulator() -> None:
    mission = _mission_far_from_home()
    estimate = estimate_mission(mission)
    primary = estimate.routes[0]
    assert primary.from_origin_m == pytest.approx(150.0, rel=2e-3)
    assert primary.distance_m == pytest.approx(250.0, rel=2e-3)
    result = run(mission, seed=1)
    assert result.status == "completed"
    # the simulator stops within the waypoint radius (3 m) of the last point
    summary = result.summary
    assert summary["distance_m"] == pytest.approx(primary.distance_m, abs=5.0)
    assert summary["sim_time_s"] == pytest.approx(primary.total_time_s, rel=0.15)


def test_the_origin_leg_is_checked_for_obstacles() -> None:
    mission = _mission_far_from_home()
    data = mission.model_dump(mode="json")
    y = 51.18 + 75 / 111_250  # a wall across the origin leg, 75 m north of home
    data["obstacles"] = [
        {
            "id": "wall",
            "points": [
                {"lat": y, "lon": -2.0302},
                {"lat": y, "lon": -2.0298},
                {"lat": y + 0.00002, "lon": -2.0298},
                {"lat": y + 0.00002, "lon": -2.0302},
            ],
        }
    ]
    from weed_core.mission.checks import check_mission

    warnings = check_mission(Mission.model_validate(data))
    assert [w.message for w in warnings if w.code == "crosses_obstacle"] == [
        "the leg from the origin to waypoint 1 passes through obstacle 'wall'"
    ]


def test_one_point_route_exports_as_a_kml_point_and_reads_back() -> None:
    mission = Mission.model_validate(
        {
            "origin": {"lat": 51.18, "lon": -2.03},
            "routes": [{"id": "stay", "waypoints": [{"lat": 51.1801, "lon": -2.0302}]}],
        }
    )
    out = write_mission(mission, "kml")
    root = parse_xml(out.data, "one.kml")
    placemark = next(e for e in root.iter() if local(e.tag) == "Placemark")
    assert [local(e.tag) for e in placemark if local(e.tag) in ("Point", "LineString")] == ["Point"]
    back = read_mission(out.data, "one.kml")
    assert [(w.lat, w.lon) for w in back.primary.waypoints] == [(51.1801, -2.0302)]


def test_simplekml_point_only_placemarks_become_a_route_in_order() -> None:
    kml = simplekml.Kml()
    for k in range(3):
        kml.newpoint(name=f"p{k}", coords=[(-2.03, 51.18 + k * 0.001)])
    mission = read_mission(kml.kml().encode(), "pins.kml")
    assert [(w.lat, w.lon, w.name) for w in mission.primary.waypoints] == [
        (51.18 + k * 0.001, -2.03, f"p{k}") for k in range(3)
    ]


def test_a_union_field_gets_one_message_without_validation_internals() -> None:
    doc = {
        "origin": {"lat": 51.18, "lon": -2.03},
        "routes": [{"id": "a", "speed": 15, "waypoints": [{"lat": 51.18, "lon": -2.03}]}],
    }
    with pytest.raises(Exception) as info:
        read_mission(json.dumps(doc).encode(), "fast.mission.json")
    assert str(info.value) == (
        "fast.mission.json: routes[0] 'a': speed: Input should be 'conservative' or 'maximum'; "
        "or should be less than or equal to 10 (got 15)"
    )


def test_exports_other_than_geojson_say_foreign_properties_are_dropped() -> None:
    mission = read_mission((FOREIGN / "feature-numeric-id.geojson").read_bytes(), "f.geojson")
    assert any(
        "properties kept from imported" in str(d) for d in write_mission(mission, "gpx").dropped
    )
    assert write_mission(mission, "geojson").dropped == []


@pytest.mark.parametrize("fmt", ["json", "geojson", "kml", "gpx"])
def test_points_of_interest_survive_a_round_trip(fmt: str) -> None:
    mission = read_mission((FOREIGN / "gpxpy-far-waypoints.gpx").read_bytes(), "far.gpx")
    (poi,) = mission.points_of_interest
    back = read_mission(write_mission(mission, fmt).data, f"back.{fmt}")
    (again,) = back.points_of_interest
    assert (again.lat, again.lon, again.name or again.id) == (poi.lat, poi.lon, "summit")


def test_stops_on_one_leg_are_inserted_in_order_along_it() -> None:
    from weed_core.mission.formats._scans import PointPlacer

    route = {"id": "r", "waypoints": [{"lat": 51.18, "lon": -2.03}, {"lat": 51.19, "lon": -2.03}]}
    notes: list = []  # type: ignore[type-arg]
    placer = PointPlacer(route, [], notes)
    for lat in (51.187, 51.183, 51.185):  # given out of order, each 2 m east of the leg
        placer.add({"lat": lat, "lon": -2.02997}, marked=None, where=f"p{lat}")
    placer.finish()
    assert [w["lat"] for w in route["waypoints"]] == [51.18, 51.183, 51.185, 51.187, 51.19]
    assert all(n.message.startswith("scan stop on route 'r', 2.1 m away") for n in notes)
