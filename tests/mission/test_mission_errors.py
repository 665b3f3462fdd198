"""Bad input gives problems that name file, item and field; never a raw pydantic dump."""

from __future__ import annotations

import json

import pytest

from weed_core.mission.errors import MissionError, Problem
from weed_core.mission.formats import read_mission


def _doc(**extra: object) -> dict[str, object]:
    doc: dict[str, object] = {
        "origin": {"lat": 51.18, "lon": -2.03},
        "routes": [
            {"id": "primary", "waypoints": [{"lat": 51.18, "lon": -2.03}]},
            {"id": "backup-a", "waypoints": [{"lat": 51.18, "lon": -2.03}] * 3},
        ],
    }
    doc.update(extra)
    return doc


def _problems(doc: object, name: str = "m.mission.json") -> list[Problem]:
    with pytest.raises(MissionError) as info:
        read_mission(json.dumps(doc).encode(), name)
    return info.value.problems


def test_problem_reads_file_item_field_message() -> None:
    p = Problem("a.plan", "routes[1] 'backup-a' waypoints[3]", "lat", "too big")
    assert str(p) == "a.plan: routes[1] 'backup-a' waypoints[3]: lat: too big"


def test_waypoint_out_of_range_names_route_waypoint_and_field() -> None:
    doc = _doc()
    doc["routes"][1]["waypoints"] = [{"lat": 51.18, "lon": -2.03}] * 3 + [{"lat": 95, "lon": 0}]  # type: ignore[index]
    (problem,) = _problems(doc)
    assert problem.file == "m.mission.json"
    assert problem.item == "routes[1] 'backup-a' waypoints[3]"
    assert problem.field == "lat"
    assert "90" in problem.message and "95" in problem.message
    assert "pydantic" not in str(problem) and "errors.pydantic.dev" not in str(problem)


def test_union_tag_does_not_leak_into_field() -> None:
    doc = _doc()
    doc["routes"][0]["heading"] = {"mode": "hold", "heading_deg": 400}  # type: ignore[index]
    (problem,) = _problems(doc)
    assert problem.item == "routes[0] 'primary'"
    assert problem.field == "heading.heading_deg"


def test_every_problem_is_reported_at_once() -> None:
    doc = _doc(settings={"sonar": {"avoid_range_m": 3.0}}, origin={"lat": 0, "lon": 181})
    problems = _problems(doc)
    where = {(p.item, p.field) for p in problems}
    assert ("origin", "lon") in where
    assert ("settings", "sonar") in where


def test_duplicate_ids_are_located() -> None:
    doc = _doc(
        obstacles=[
            {
                "id": "primary",
                "points": [
                    {"lat": 51.18, "lon": -2.03},
                    {"lat": 51.181, "lon": -2.03},
                    {"lat": 51.181, "lon": -2.031},
                ],
            }
        ]
    )
    (problem,) = _problems(doc)
    assert problem.item == "obstacles[0] 'primary'"
    assert problem.field == "id"
    assert "duplicate" in problem.message


def test_unknown_field_is_named() -> None:
    doc = _doc()
    doc["routes"][0]["waypoints"][0]["altitude"] = 3  # type: ignore[index]
    (problem,) = _problems(doc)
    assert (problem.item, problem.field) == ("routes[0] 'primary' waypoints[0]", "altitude")
    assert "not permitted" in problem.message


def test_not_json_names_line_and_column() -> None:
    with pytest.raises(MissionError) as info:
        read_mission(b'{"origin": {"lat": 1,,}}', "broken.mission.json")
    assert "line 1" in str(info.value) and str(info.value).startswith("broken.mission.json: ")
