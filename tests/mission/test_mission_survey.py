"""The planner's inputs (survey, interest areas, valued points) load, validate, travel in files."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import shapely
from mission_samples import ORIGIN, at, box, ll, wp
from shapely.geometry import mapping

from weed_core.mission.checks import check_mission
from weed_core.mission.errors import MissionError
from weed_core.mission.formats import load_mission, read_mission, write_mission
from weed_core.mission.model import (
    Geofence,
    InterestArea,
    LatLon,
    Mission,
    PointOfInterest,
    Route,
    Survey,
)

MISSIONS = Path(__file__).resolve().parents[2] / "missions"


def _mission(survey: Survey | None, **kwargs: object) -> Mission:
    return Mission(
        origin=LatLon(lat=ORIGIN[0], lon=ORIGIN[1]),
        routes=(Route(id="primary", waypoints=(wp(0, 0), wp(100, 0))),),
        geofence=Geofence(points=box(0, 0, 400, 400)),
        survey=survey,
        interest_areas=(
            InterestArea(id="market", name="Market", points=box(50, 50, 40, 30), value=3.0),
            # clockwise on purpose: GeoJSON writes counter-clockwise and must restore it
            InterestArea(id="yard", points=tuple(reversed(box(-60, 40, 20, 20))), value=0.5),
        ),
        points_of_interest=(
            PointOfInterest(id="well", lat=at(10, -50)[0], lon=at(10, -50)[1], value=2.0),
            PointOfInterest(id="sign", lat=at(-10, -50)[0], lon=at(-10, -50)[1], value=0.0),
        ),
        **kwargs,  # type: ignore[arg-type]
    )


AREA_SURVEY = Survey(
    area=box(0, 0, 300, 300), target_class="person", reserve_fraction=0.2, end=ll(100, 0)
)
FENCE_SURVEY = Survey(target_class="vehicle")


@pytest.mark.parametrize("survey", [AREA_SURVEY, FENCE_SURVEY, None])
@pytest.mark.parametrize("fmt", ["json", "geojson"])
def test_survey_and_interest_areas_round_trip_exactly(survey: Survey | None, fmt: str) -> None:
    mission = _mission(survey)
    out = write_mission(mission, fmt)
    assert out.dropped == []
    assert read_mission(out.data, f"x{out.extension}") == mission


def test_geojson_writes_survey_and_interest_roles() -> None:
    doc = json.loads(write_mission(_mission(AREA_SURVEY), "geojson").data)
    roles = [f["properties"]["role"] for f in doc["features"]]
    assert roles.count("interest") == 2 and roles.count("survey") == 1
    survey = next(f for f in doc["features"] if f["properties"]["role"] == "survey")
    assert survey["geometry"]["type"] == "Polygon"
    assert survey["properties"]["target_class"] == "person"
    market = next(f for f in doc["features"] if f["properties"].get("id") == "market")
    assert market["properties"]["value"] == 3.0 and market["properties"]["name"] == "Market"
    # A survey of the geofence has no polygon: it travels in the top-level member.
    doc = json.loads(write_mission(_mission(FENCE_SURVEY), "geojson").data)
    assert "survey" not in [f["properties"]["role"] for f in doc["features"]]
    assert doc["weed"]["survey"]["area"] is None


def test_geojson_drawn_by_another_tool_gives_interest_areas_and_survey() -> None:
    # Polygons built by shapely (not our writer), as a user's GIS would hand them over.
    market = shapely.box(*at(0, 0)[::-1], *at(60, 40)[::-1])
    town = shapely.box(*at(-200, -200)[::-1], *at(200, 200)[::-1])
    doc = {
        "type": "FeatureCollection",
        "features": [
            {
                "type": "Feature",
                "geometry": {
                    "type": "LineString",
                    "coordinates": [[-2.03, 51.18], [-2.029, 51.18]],
                },
                "properties": {"role": "route"},
            },
            {
                "type": "Feature",
                "id": "market",
                "geometry": mapping(market),
                "properties": {"role": "interest", "value": 4, "source": "intel"},
            },
            {
                "type": "Feature",
                "geometry": mapping(town),
                "properties": {"role": "survey", "target_class": "ied"},
            },
        ],
    }
    mission = read_mission(json.dumps(doc).encode(), "drawn.geojson")
    (area,) = mission.interest_areas
    assert area.id == "market" and area.value == 4.0 and area.properties == {"source": "intel"}
    assert mission.survey is not None and mission.survey.target_class == "ied"
    assert mission.survey.area is not None and len(mission.survey.area) == 4
    assert mission.survey.reserve_fraction == 0.1


@pytest.mark.parametrize("fmt", ["plan", "gpx", "kml", "waypoints"])
def test_other_formats_say_they_drop_the_planner_inputs(fmt: str) -> None:
    out = write_mission(_mission(AREA_SURVEY), fmt)
    lines = [c.message for c in out.dropped if c.kind == "dropped"]
    assert any(m.startswith("the survey") for m in lines), lines
    assert any(m.startswith("2 interest area(s)") for m in lines), lines
    assert any(m.startswith("values of points of interest") for m in lines), lines


def _problems(doc: dict[str, object]) -> list[tuple[str, str, str]]:
    with pytest.raises(MissionError) as info:
        read_mission(json.dumps(doc).encode(), "m.mission.json")
    return [(p.item, p.field, p.message) for p in info.value.problems]


def _doc(**extra: object) -> dict[str, object]:
    doc: dict[str, object] = {
        "origin": {"lat": ORIGIN[0], "lon": ORIGIN[1]},
        "routes": [{"id": "primary", "waypoints": [{"lat": ORIGIN[0], "lon": ORIGIN[1]}]}],
    }
    doc.update(extra)
    return doc


def _ring(points: tuple[LatLon, ...]) -> list[dict[str, float]]:
    return [p.model_dump() for p in points]


def test_negative_interest_value_names_the_area_and_field() -> None:
    doc = _doc(interest_areas=[{"id": "market", "points": _ring(box(0, 0, 10, 10)), "value": -1}])
    ((item, field, message),) = _problems(doc)
    assert item == "interest_areas[0] 'market'" and field == "value"
    assert "0" in message


def test_unknown_target_class_names_the_survey_field() -> None:
    ((item, field, message),) = _problems(_doc(survey={"target_class": "tank"}))
    assert (item, field) == ("survey", "target_class")
    assert "ied" in message and "vehicle" in message


def test_reserve_of_the_whole_budget_is_refused() -> None:
    ((item, field, _),) = _problems(_doc(survey={"reserve_fraction": 1.0}))
    assert (item, field) == ("survey", "reserve_fraction")


def test_crossed_interest_polygon_says_where() -> None:
    bow = [ll(0, 0), ll(10, 10), ll(10, 0), ll(0, 10)]
    doc = _doc(interest_areas=[{"id": "bow", "points": _ring(tuple(bow))}])
    ((item, field, message),) = _problems(doc)
    assert item == "interest_areas[0] 'bow'" and field == "points"
    assert "self-intersection" in message


def test_interest_id_clashing_with_a_point_of_interest_is_refused() -> None:
    doc = _doc(
        points_of_interest=[{"id": "x", "lat": ORIGIN[0], "lon": ORIGIN[1]}],
        interest_areas=[{"id": "x", "points": _ring(box(0, 0, 10, 10))}],
    )
    ((item, field, message),) = _problems(doc)
    assert (item, field) == ("interest_areas[0] 'x'", "id")
    assert "duplicate id 'x'" in message and "points_of_interest[0]" in message


def test_point_of_interest_value_defaults_to_one() -> None:
    mission = read_mission(
        json.dumps(_doc(points_of_interest=[{"id": "p", "lat": 51.18, "lon": -2.03}])).encode(),
        "m.mission.json",
    )
    assert mission.points_of_interest[0].value == 1.0


def test_interest_area_outside_the_geofence_is_a_check_naming_it() -> None:
    mission = _mission(None).model_copy(
        update={
            "interest_areas": (
                InterestArea(id="far", name="Far farm", points=box(200, 0, 100, 40)),
                InterestArea(id="inside", points=box(0, 0, 10, 10)),
            )
        }
    )
    (warning,) = [w for w in check_mission(mission) if w.code == "interest_outside_geofence"]
    assert warning.item == "interest area 'Far farm' (far)" and warning.field == "points"
    assert "50%" in warning.message  # half of the 100 m wide box is past the fence at x = 200


def test_survey_end_outside_the_geofence_is_a_check() -> None:
    mission = _mission(Survey(end=ll(500, 0)))
    codes = {(w.code, w.field) for w in check_mission(mission)}
    assert ("survey_outside_geofence", "end") in codes


def test_example_missions_load_without_planner_fields() -> None:
    for path in sorted(MISSIONS.glob("*.mission.json")):
        mission = load_mission(path)
        assert mission.survey is None and mission.interest_areas == ()
