"""Other tools' own test files (tests/data/formats/sourced) load as those tools load them.

Each file is another project's public test data (see its ``SOURCES.md``); expected positions
come from the file itself, read here with the other tool's library (pymavlink's ``mavwp``) or
the standard library, never from our reader.
"""

from __future__ import annotations

import hashlib
import json
import re
import socket
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from pymavlink import mavwp  # type: ignore[import-untyped]
from pymavlink.dialects.v20 import ardupilotmega  # type: ignore[import-untyped]

from weed_core.geo import distance_m
from weed_core.mission.errors import MissionError
from weed_core.mission.formats import ImportResult, import_mission, mission_name_from_filename

SOURCED = Path(__file__).resolve().parents[1] / "data" / "formats" / "sourced"


def _load(name: str) -> ImportResult:
    return import_mission((SOURCED / name).read_bytes(), name)


def _changes(result: ImportResult) -> dict[str, list[str]]:
    out: dict[str, list[str]] = {}
    for change in result.notes:
        out.setdefault(change.where, []).append(f"{change.kind}: {change.message}")
    return out


def test_every_sourced_file_is_the_one_sources_md_names() -> None:
    table = (SOURCED / "SOURCES.md").read_text()
    rows = re.findall(r"^\| `([^`]+)` \|.*\| ([0-9a-f]{64}) \|$", table, re.MULTILINE)
    assert len(rows) == 15
    for name, digest in rows:
        assert hashlib.sha256((SOURCED / name).read_bytes()).hexdigest() == digest, name
    on_disk = {str(p.relative_to(SOURCED)) for p in SOURCED.rglob("*") if p.is_file()}
    assert on_disk - {"SOURCES.md"} == {name for name, _ in rows}


# --- item 8: comments ----------------------------------------------------------------------


def test_wpl_with_comment_lines_loads_as_pymavlink_loads_it() -> None:
    path = SOURCED / "ardupilot" / "items.txt"
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(path)) == 28  # pymavlink: home and 27 items, comments skipped
    positions = {16, 19, 82}  # the MAV_CMDs our reader drives to (waypoint, loiter time, spline)
    expected = [
        (w.x, w.y)
        for w in (loader.wp(i) for i in range(1, loader.count()))
        if w.command in positions
    ]
    result = _load("ardupilot/items.txt")
    route = result.mission.primary
    assert [(wp.lat, wp.lon) for wp in route.waypoints] == expected
    assert len(expected) == 13
    assert route.waypoints[0].lat == pytest.approx(-35.35575144, abs=1e-12)
    home = loader.wp(0)
    assert (result.mission.origin.lat, result.mission.origin.lon) == pytest.approx((home.x, home.y))
    assert route.waypoints[3].pause_s == 0
    assert route.waypoints[4].pause_s == 22  # row 10, LOITER_TIME: param 1 is 22 s
    changes = _changes(result)
    assert changes["lines 2-57"] == ["dropped: 29 comment line(s) (#) skipped, as pymavlink does"]


def test_wpl_ignored_commands_are_named_as_pymavlink_names_them() -> None:
    result = _load("ardupilot/items.txt")
    names = ardupilotmega.enums["MAV_CMD"]
    loader = mavwp.MAVWPLoader()
    loader.load(str(SOURCED / "ardupilot" / "items.txt"))
    skipped = {
        names[w.command].name
        for w in (loader.wp(i) for i in range(1, loader.count()))
        if w.command not in (16, 19, 178)
    }
    said = {c.message.split(" ")[0] for c in result.notes if "ignored" in c.message}
    assert said == skipped
    assert "MAV_CMD_NAV_ARC_WAYPOINT" in said and "MAV_CMD_DO_JUMP_TAG" in said
    assert not any(re.search(r"command \d+", str(c)) for c in result.notes)


def test_plan_with_a_comment_reads_as_mavsdk_reads_it_with_a_note() -> None:
    result = _load("px4/fw_mission.plan")
    mission = result.mission
    assert [(w.lat, w.lon) for w in mission.primary.waypoints] == [
        (47.395991354538396, 8.54774933263701),
        (47.395990640081514, 8.542164833009195),
    ]
    assert (mission.origin.lat, mission.origin.lon) == (47.3977525, 8.5456078)
    (note,) = _changes(result)["line 82"]
    assert note.startswith("dropped: comments (// or /* */)") and "MAVSDK" in note
    assert "MAV_CMD_NAV_LOITER_TO_ALT ignored" in _changes(result)["mission.items[3]"][0]


def test_comment_like_text_inside_a_string_is_kept_and_a_broken_plan_says_why() -> None:
    doc = json.loads(re.sub(rb"//[^\n]*", b"", (SOURCED / "px4/fw_mission.plan").read_bytes()))
    doc["groundStation"] = "see https://example.org/a/*b*/c // not a comment"
    result = import_mission(json.dumps(doc).encode(), "url.plan")
    assert not any("comment" in str(c) for c in result.notes)
    broken = (SOURCED / "px4/fw_mission.plan").read_bytes().replace(b'"version": 1\n}', b"")
    with pytest.raises(MissionError, match="not valid JSON"):
        import_mission(broken, "broken.plan")
    comment = b"// loiter_radius = 75, loiterClockwise = 1"
    plan = (SOURCED / "px4/fw_mission.plan").read_bytes()
    assert import_mission(plan.replace(comment, b"//\n" * 1000), "many.plan").mission
    with pytest.raises(MissionError, match="not valid JSON"):  # no plan has so many comments
        import_mission(plan.replace(comment, b"//\n" * 1001), "flood.plan")


# --- item 9: QGC's legacy .mission ---------------------------------------------------------


def test_qgc_legacy_mission_is_read_as_qgc_reads_it() -> None:
    result = _load("qgroundcontrol/OldFileFormat.mission")
    assert result.format == "plan"
    mission = result.mission
    assert (mission.origin.lat, mission.origin.lon) == (47.660137763851573, -122.29411931627152)
    assert [(w.lat, w.lon) for w in mission.primary.waypoints] == [
        (47.660239429999997, -122.29371564),
        (47.660368599999998, -122.29426013),
    ]
    changes = _changes(result)
    assert "legacy .mission (version 2)" in changes[""][0]
    # QGC's own test loads 7 visual items: home and the file's 6; each of the 6 is accounted for
    # (4 named as ignored, 2 waypoints), under the file's own keys.
    ignored = [w for w in changes if w.startswith("items[")]
    assert ignored == ["items[0]", "items[1]", "items[2]", "items[5]"]
    assert "MAV_CMD_NAV_TAKEOFF" in changes["items[0]"][0]
    assert mission_name_from_filename("OldFileFormat.mission") == "OldFileFormat"


def test_qgc_legacy_mission_named_json_is_sniffed_and_its_problems_use_its_keys() -> None:
    doc = json.loads((SOURCED / "qgroundcontrol/OldFileFormat.mission").read_bytes())
    assert import_mission(json.dumps(doc).encode(), "old.json").format == "plan"
    doc["items"][3]["params"][0] = 1e6
    with pytest.raises(MissionError) as info:
        import_mission(json.dumps(doc).encode(), "old.mission")
    assert info.value.problems[0].item == "items[3]"
    doc["version"] = 7
    with pytest.raises(MissionError, match=r"QGroundControl \.mission of version '7'"):
        import_mission(json.dumps(doc).encode(), "old.mission")


# --- item 10: KML ids, foreign ExtendedData, empty placemarks -----------------------------


def _kml_lines(name: str) -> list[list[tuple[float, float]]]:
    """Every LineString's (lat, lon) pairs, read with ElementTree."""
    ns = {"k": "http://www.opengis.net/kml/2.2"}
    root = ET.parse(SOURCED / name).getroot()
    out = []
    for node in root.iterfind(".//k:LineString/k:coordinates", ns):
        pairs = [tuple(map(float, t.split(",")[:2])) for t in (node.text or "").split()]
        out.append([(lat, lon) for lon, lat in pairs])
    return out


def test_kml_placemarks_of_one_name_get_distinct_ids_as_gpx_does() -> None:
    result = _load("gpsbabel/earth-expertgps.kml")
    mission = result.mission
    assert [r.id for r in mission.routes] == ["Path", "Path-2"]
    lines = _kml_lines("gpsbabel/earth-expertgps.kml")
    for route, line in zip(mission.routes, lines, strict=True):
        assert (route.waypoints[0].lat, route.waypoints[0].lon) == line[0]
        assert (route.waypoints[-1].lat, route.waypoints[-1].lon) == line[-1]
    ids = [p.id for p in mission.points_of_interest]
    assert len(ids) == len(set(ids)) == 132


def test_kml_extended_data_named_type_is_kept_as_a_foreign_property() -> None:
    for name in ("togeojson/multitrack.kml", "togeojson/non_gx_multitrack.kml"):
        route = _load(name).mission.primary
        assert route.properties == {"type": "walking"}, name
        assert (route.waypoints[0].lat, route.waypoints[0].lon) == (51.050583, 3.68217), name


def test_kml_track_with_an_85_km_jump_is_refused_naming_the_leg() -> None:
    # togeojson's gxmultitrack.kml: its second track jumps one degree of longitude and back.
    with pytest.raises(MissionError) as info:
        _load("togeojson/gxmultitrack.kml")
    first = info.value.problems[0]
    assert first.item == "routes[1] '12-04-2014-11:24-AM-2' waypoints[3]"
    assert "85 km long" in first.message and "(-40.139556, -71.324839)" in first.message
    assert "type" not in str(info.value)  # the ExtendedData no longer reaches the model


def test_location_history_keeps_the_usable_placemarks_with_a_note() -> None:
    result = _load("togeojson/addresses.kml")
    mission = result.mission
    moving = mission.primary
    assert moving.name == "Moving" and moving.properties == {
        "Category": "Moving",
        "Distance": "173",
    }
    assert [(w.lat, w.lon) for w in moving.waypoints] == [
        (13.7987389, 100.5513698),
        (13.7992727, 100.5515619),
    ]
    hotel = next(p for p in mission.points_of_interest if p.name == "Lub d - Bangkok Siam")
    assert (hotel.lat, hotel.lon) == (13.746737, 100.52868400000001)
    assert _changes(result)["Placemark[0]"] == ["dropped: 1 Point(s) without coordinates"]


# --- item 11: 0, 0 and far legs -------------------------------------------------------------


def test_ardurover_waypoint_at_zero_zero_is_where_the_rover_is() -> None:
    result = _load("ardupilot/end-mission.txt")
    (wp,) = result.mission.primary.waypoints
    assert (wp.lat, wp.lon) == (-35.363262, 149.165237)  # home, the rover's position then
    assert "'where the vehicle is' to ArduPilot" in _changes(result)["line 3"][0]


def test_zero_zero_after_a_waypoint_keeps_the_rover_there_and_adds_its_hold() -> None:
    text = (SOURCED / "ardupilot/end-mission.txt").read_text()
    rows = text.splitlines()
    before = "2\t0\t3\t16\t5\t0\t0\t0\t-35.3633\t149.1653\t0\t1"
    zero = rows[2].replace("1\t0\t3\t16\t0.000000", "3\t0\t3\t16\t7.000000")
    data = "\n".join([rows[0], rows[1], before, zero]) + "\n"
    route = import_mission(data.encode(), "z.waypoints").mission.primary
    assert [(w.lat, w.lon, w.pause_s) for w in route.waypoints] == [(-35.3633, 149.1653, 12.0)]


def test_zero_zero_in_a_px4_plan_is_refused_naming_the_item() -> None:
    doc = json.loads(re.sub(rb"//[^\n]*", b"", (SOURCED / "px4/fw_mission.plan").read_bytes()))
    doc["mission"]["items"][2]["params"][4:6] = [0, 0]
    with pytest.raises(MissionError) as info:
        import_mission(json.dumps(doc).encode(), "px4.plan")
    (problem,) = info.value.problems
    assert problem.item == "mission.items[2]" and "not for ArduPilot" in problem.message


def test_a_leg_far_outside_the_mission_is_refused_with_its_length() -> None:
    text = (SOURCED / "ardupilot/end-mission.txt").read_text()
    data = text.replace("0.000000\t0.000000\t100.000000", "1.000000\t1.000000\t100.000000")
    with pytest.raises(MissionError) as info:
        import_mission(data.encode(), "far.waypoints")
    (problem,) = info.value.problems
    assert problem.item == "routes[0] 'primary' waypoints[0]"
    km = distance_m(-35.363262, 149.165237, 1.0, 1.0) / 1000
    leg = f"from home (-35.363262, 149.165237) to (1.000000, 1.000000) is {km:,.0f} km long"
    assert leg in problem.message and "the limit is 50 km a leg" in problem.message


# --- item 13: messages ---------------------------------------------------------------------


def test_too_many_lines_says_the_limit_and_which_feature() -> None:
    with pytest.raises(MissionError) as info:
        _load("geojson-path-finder/network.json")
    (problem,) = info.value.problems
    assert problem.item == "features[32]"
    assert "route 33 of 44 LineStrings; a mission holds at most 32 routes" in problem.message
    assert "Tuple should" not in problem.message


def test_mission_name_keeps_the_whole_stem() -> None:
    assert mission_name_from_filename("gpx1.1_with_extensions.gpx") == "gpx1.1_with_extensions"
    assert mission_name_from_filename("uploads/wpt.gpx.geojson") == "wpt"
    assert mission_name_from_filename("field v2.mission.json") == "field v2"
    assert mission_name_from_filename(".kml") == ""


def test_the_commented_plan_reads_as_mavsdk_reads_it_without_the_comment() -> None:
    """MAVSDK's importer reads the same items as we do from the plan, its comment cut out.

    The MAVSDK PX4's tests use (jsoncpp) skips the comment itself; the installed MAVSDK 4.1
    refuses a commented file, so the comment is cut here, by hand, for it.
    """
    mavsdk = pytest.importorskip("mavsdk")
    from mavsdk.plugins.mission_raw import MissionRaw

    vehicle = mavsdk.Mavsdk(
        mavsdk.Configuration.create_with_component_type(mavsdk.ComponentType.AUTOPILOT)
    )
    ground = mavsdk.Mavsdk(
        mavsdk.Configuration.create_with_component_type(mavsdk.ComponentType.GROUND_STATION)
    )
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    try:
        vehicle.add_any_connection(f"udpin://127.0.0.1:{port}")
        ground.add_any_connection(f"udpout://127.0.0.1:{port}")
        system = ground.first_autopilot(30.0)
        assert system is not None, "MAVSDK saw no autopilot"
        text = (SOURCED / "px4" / "fw_mission.plan").read_text()
        cut = text.replace("  // loiter_radius = 75, loiterClockwise = 1", "")
        assert cut != text
        imported = MissionRaw(system).import_qgroundcontrol_mission_from_string(cut)
    finally:
        ground.destroy()
        vehicle.destroy()
    theirs = [(item.x / 1e7, item.y / 1e7) for item in imported.mission_items if item.command == 16]
    ours = [(w.lat, w.lon) for w in _load("px4/fw_mission.plan").mission.primary.waypoints]
    assert len(imported.mission_items) == 5  # every item, the commented one included
    for (a, b), (c, d) in zip(ours, theirs, strict=True):
        assert a == pytest.approx(c, abs=1e-7) and b == pytest.approx(d, abs=1e-7)
    loiter = next(i for i in imported.mission_items if i.command == 31)
    assert (loiter.param1, loiter.param2) == (75.0, 1.0)  # the params before the comment
