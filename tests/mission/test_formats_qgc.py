"""QGroundControl .plan and WPL 110: hand-written fixtures in, rover plans out."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from mission_samples import rich_mission

from weed_core.geo import distance_m
from weed_core.mission.errors import MissionError
from weed_core.mission.formats import import_mission, read_mission, write_mission

DATA = Path(__file__).parents[1] / "data" / "formats"


def test_plan_fixture_waypoints_pauses_speeds_and_survey() -> None:
    result = import_mission((DATA / "rover-survey.plan").read_bytes(), "rover-survey.plan")
    route = result.mission.primary
    assert result.format == "plan"
    positions = [(w.lat, w.lon) for w in route.waypoints]
    # start, LOITER_TIME, the survey's four generated waypoints, the last waypoint
    assert positions == [
        (51.18, -2.03),
        (51.1805, -2.03),
        (51.181, -2.03),
        (51.181, -2.028),
        (51.1812, -2.028),
        (51.1812, -2.03),
        (51.182, -2.029),
    ]
    assert route.waypoints[1].pause_s == 20  # LOITER_TIME param 1
    assert route.waypoints[6].pause_s == 5  # NAV_WAYPOINT hold time
    assert route.waypoints[0].speed_mps == 1.2  # DO_CHANGE_SPEED after the first waypoint
    assert route.speed == 1.5  # cruiseSpeed
    assert result.mission.origin.lat == 51.1799
    assert any("survey expanded" in str(n) for n in result.notes)
    assert any("RETURN_TO_LAUNCH ignored" in str(n) for n in result.notes)


def test_plan_fixture_fences_and_rally_points() -> None:
    mission = read_mission((DATA / "rover-survey.plan").read_bytes(), "rover-survey.plan")
    assert mission.geofence is not None and len(mission.geofence.points) == 4
    assert len(mission.nogo) == 2  # the exclusion polygon and the exclusion circle
    circle = max(mission.nogo, key=lambda a: len(a.points))
    assert len(circle.points) == 36
    for p in circle.points:
        assert distance_m(51.1815, -2.0285, p.lat, p.lon) == pytest.approx(15.0, abs=1e-6)
    assert [(p.lat, p.lon) for p in mission.rally_points] == [(51.1798, -2.0305), (51.183, -2.027)]


def test_plan_export_is_a_rover_plan_qgc_loads() -> None:
    mission = rich_mission()
    out = write_mission(mission, "plan")
    doc = json.loads(out.data)
    assert doc["fileType"] == "Plan" and doc["version"] == 1
    assert {"mission", "geoFence", "rallyPoints"} <= set(doc)
    m = doc["mission"]
    assert (m["version"], m["firmwareType"], m["vehicleType"]) == (2, 3, 10)
    assert m["plannedHomePosition"] == [mission.origin.lat, mission.origin.lon, 0]
    for seq, item in enumerate(m["items"], start=1):
        assert item["type"] == "SimpleItem" and len(item["params"]) == 7
        assert item["doJumpId"] == seq and item["autoContinue"] is True
    waypoints = [i for i in m["items"] if i["command"] == 16]
    assert len(waypoints) == len(mission.primary.waypoints)
    assert waypoints[1]["params"][0] == 5.0  # the pause as hold time
    assert doc["geoFence"]["version"] == 2 and doc["rallyPoints"]["version"] == 2
    assert doc["geoFence"]["polygons"][0]["inclusion"] is True
    assert any("backup route" in str(d) for d in out.dropped)
    assert any("scan" in str(d) for d in out.dropped)


def test_plan_round_trip_keeps_primary_route_fence_and_rally() -> None:
    mission = rich_mission()
    back = read_mission(write_mission(mission, "plan").data, "x.plan")
    assert [(w.lat, w.lon, w.pause_s, w.speed_mps) for w in back.primary.waypoints] == [
        (w.lat, w.lon, w.pause_s, w.speed_mps) for w in mission.primary.waypoints
    ]
    assert back.primary.speed == "maximum"
    assert back.geofence is not None and mission.geofence is not None
    assert set(back.geofence.points) == set(mission.geofence.points)
    assert back.rally_points == mission.rally_points
    assert len(back.nogo) == len(mission.nogo) + 2  # two polygon obstacles came back as no-go


def test_plan_with_bad_params_names_the_item() -> None:
    doc = json.loads((DATA / "rover-survey.plan").read_bytes())
    doc["mission"]["items"][2]["params"] = [1, 2, 3]
    with pytest.raises(MissionError) as info:
        read_mission(json.dumps(doc).encode(), "bad.plan")
    assert str(info.value) == "bad.plan: mission.items[2]: params: must hold exactly 7 entries"


def test_structure_scan_is_refused_with_a_clear_message() -> None:
    doc = json.loads((DATA / "rover-survey.plan").read_bytes())
    doc["mission"]["items"][3]["complexItemType"] = "StructureScan"
    with pytest.raises(MissionError) as info:
        read_mission(json.dumps(doc).encode(), "bad.plan")
    (p,) = info.value.problems
    assert p.item == "mission.items[3]" and p.field == "complexItemType"
    assert "cannot be expanded" in p.message


def test_survey_without_generated_items_is_refused() -> None:
    doc = json.loads((DATA / "rover-survey.plan").read_bytes())
    doc["mission"]["items"][3]["TransectStyleComplexItem"] = {"version": 1}
    with pytest.raises(MissionError, match="no generated transects"):
        read_mission(json.dumps(doc).encode(), "bad.plan")


def test_wpl_fixture_home_row_loiter_and_speeds() -> None:
    mission = read_mission((DATA / "rover.waypoints").read_bytes(), "rover.waypoints")
    assert (mission.origin.lat, mission.origin.lon) == (51.1799, -2.0301)
    route = mission.primary
    assert [(w.lat, w.lon) for w in route.waypoints] == [
        (51.18, -2.03),
        (51.1805, -2.03),
        (51.181, -2.029),
        (51.1815, -2.029),
    ]
    assert route.speed == 0.9 and route.waypoints[1].pause_s == 12
    assert route.waypoints[2].speed_mps == 1.6


def test_wpl_export_has_home_row_and_twelve_tab_fields() -> None:
    mission = rich_mission()
    out = write_mission(mission, "waypoints")
    lines = out.data.decode().splitlines()
    assert lines[0] == "QGC WPL 110"
    rows = [line.split("\t") for line in lines[1:]]
    assert all(len(r) == 12 for r in rows)
    assert rows[0][:4] == ["0", "1", "0", "16"]
    assert (float(rows[0][8]), float(rows[0][9])) == (mission.origin.lat, mission.origin.lon)
    back = read_mission(out.data, "x.txt")
    assert [(w.lat, w.lon) for w in back.primary.waypoints] == [
        (w.lat, w.lon) for w in mission.primary.waypoints
    ]
    assert any("WPL has none" in str(d) for d in out.dropped)


def test_wpl_row_with_wrong_field_count_is_refused() -> None:
    text = (DATA / "rover.waypoints").read_text().replace("\t1\n", "\t1\t9\n", 1)
    with pytest.raises(MissionError) as info:
        read_mission(text.encode(), "r.waypoints")
    assert str(info.value) == "r.waypoints: line 2: -: has 13 fields, expected 12"


def test_plan_latitude_out_of_range_names_the_plan_item() -> None:
    doc = json.loads((DATA / "rover-survey.plan").read_bytes())
    doc["mission"]["items"][4]["params"][4] = 95.0
    with pytest.raises(MissionError) as info:
        read_mission(json.dumps(doc).encode(), "far.plan")
    assert str(info.value) == (
        "far.plan: mission.items[4]: params 5-6 (lat, lon): latitude 95.0 is outside -90..90"
    )


def test_wpl_longitude_out_of_range_names_the_line() -> None:
    text = (DATA / "rover.waypoints").read_text().replace("-2.029\t", "-200.5\t", 1)
    with pytest.raises(MissionError) as info:
        read_mission(text.encode(), "far.waypoints")
    assert str(info.value).startswith("far.waypoints: line 6: params 5-6 (lat, lon): longitude")
