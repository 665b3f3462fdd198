"""Scans in .plan and WPL exports: turns in place an ArduPilot rover executes, read back as scans.

The items are checked against pymavlink's own MAVLink definitions (command numbers and what
each param means) and pymavlink's WPL loader, and a WPL file written by pymavlink's
``MAVWPLoader`` is read back as the scan it describes.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from mission_samples import wp
from pymavlink import mavutil, mavwp

from weed_core.mission.formats import import_mission, read_mission, write_mission
from weed_core.mission.model import Mission, Route, Scan

MAV = mavutil.mavlink
ORIGIN = {"lat": 51.18, "lon": -2.03}


def scanning_mission() -> Mission:
    """A route with a full-turn scan, a sector scan across north and a paused plain point."""
    route = Route(
        id="primary",
        waypoints=(
            wp(0, 0),
            wp(50, 0, scan=Scan()),
            wp(100, 0, pause_s=4.0, scan=Scan(sweep_deg=120, center_deg=10)),
            wp(150, 0),
        ),
    )
    return Mission.model_validate({"origin": ORIGIN, "routes": [route.model_dump()]})


@pytest.mark.parametrize("kind", ["plan", "waypoints"])
def test_scans_round_trip_through_plan_and_wpl(kind: str) -> None:
    mission = scanning_mission()
    out = write_mission(mission, kind)
    back = read_mission(out.data, f"x.{kind}")
    scans = [
        (w.scan.sweep_deg, w.scan.center_deg) if w.scan else None for w in back.primary.waypoints
    ]
    assert scans == [None, (360.0, None), (120.0, 10.0), None]
    assert [w.pause_s for w in back.primary.waypoints] == [0.0, 0.0, 4.0, 0.0]
    # default rate and no frame step: nothing about the scans is lost
    assert not any("scan" in str(d) for d in out.dropped)


def test_a_tuned_scan_says_its_rate_is_lost() -> None:
    mission = scanning_mission()
    route = mission.primary
    wps = list(route.waypoints)
    wps[1] = wps[1].model_copy(update={"scan": Scan(rate_deg_s=10, frame_step_deg=15)})
    tuned = mission.model_copy(
        update={"routes": (route.model_copy(update={"waypoints": tuple(wps)}),)}
    )
    out = write_mission(tuned, "plan")
    assert any("turn rate and frame step of 1 scan" in str(d) for d in out.dropped)


def test_plan_scan_items_are_rover_turns_as_mavlink_defines_them() -> None:
    doc = json.loads(write_mission(scanning_mission(), "plan").data)
    items = doc["mission"]["items"]
    turns = [i for i in items if i["command"] == MAV.MAV_CMD_NAV_SET_YAW_SPEED]
    # full turn: 4 relative quarter turns; sector: one absolute turn to 310 deg, then 2 x 60 deg
    assert [(t["params"][0], t["params"][2]) for t in turns] == [
        (90.0, 1.0),
        (90.0, 1.0),
        (90.0, 1.0),
        (90.0, 1.0),
        (310.0, 0.0),
        (60.0, 1.0),
        (60.0, 1.0),
    ]
    for t in turns:
        assert t["frame"] == MAV.MAV_FRAME_MISSION and t["params"][1] == 0.0  # speed 0: in place
        assert "Altitude" not in t  # no position, as QGC writes a DO_CHANGE_SPEED
    # pymavlink's definitions say param 3 is "relative" and must be 0 or 1
    assert "Relative" in MAV.enums["MAV_CMD"][MAV.MAV_CMD_NAV_SET_YAW_SPEED].param[3]
    known = set(MAV.enums["MAV_CMD"])
    assert all(i["command"] in known for i in items)
    # each scan follows its waypoint directly, so the rover turns when it is there
    seq = [i["command"] for i in items]
    first = seq.index(MAV.MAV_CMD_NAV_SET_YAW_SPEED)
    assert seq[first - 1] == MAV.MAV_CMD_NAV_WAYPOINT


def test_pymavlink_loads_our_wpl_with_the_scan_turns(tmp_path: Path) -> None:
    path = tmp_path / "scan.waypoints"
    path.write_bytes(write_mission(scanning_mission(), "waypoints").data)
    loader = mavwp.MAVWPLoader()
    count = loader.load(str(path))
    commands = [loader.wp(k).command for k in range(count)]
    assert commands.count(MAV.MAV_CMD_NAV_SET_YAW_SPEED) == 7
    assert commands[0] == MAV.MAV_CMD_NAV_WAYPOINT  # home row


def test_a_wpl_written_by_pymavlink_reads_back_as_a_scan(tmp_path: Path) -> None:
    loader = mavwp.MAVWPLoader()

    def add(command: int, p1: float, p2: float, p3: float, lat: float, lon: float) -> None:
        frame = MAV.MAV_FRAME_MISSION if command == 213 else MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT
        seq = loader.count()
        loader.add(
            MAV.MAVLink_mission_item_message(
                1, 1, seq, frame, command, 0, 1, p1, p2, p3, 0, lat, lon, 0
            )
        )

    add(16, 0, 0, 0, 51.18, -2.03)  # home
    add(16, 0, 0, 0, 51.18, -2.03)
    add(16, 2, 0, 0, 51.181, -2.03)
    add(213, 45, 0, 0, 0, 0)  # absolute to 45 deg
    add(213, 90, 0, 1, 0, 0)
    add(93, 3, -1, -1, 0, 0)  # NAV_DELAY 3 s: more pause at the point
    add(213, 30, 1.5, 1, 0, 0)  # a turn while driving on: not a scan
    add(16, 0, 0, 0, 51.182, -2.03)
    path = tmp_path / "pymavlink.waypoints"
    loader.save(str(path))
    result = import_mission(path.read_bytes(), path.name)
    back, notes = result.mission, result.notes
    second = back.primary.waypoints[1]
    assert second.scan is not None
    assert (second.scan.sweep_deg, second.scan.center_deg) == (90.0, 90.0)
    assert second.pause_s == 5.0
    assert back.primary.waypoints[2].scan is None
    assert any("NAV_SET_YAW_SPEED while driving ignored" in str(n) for n in notes)
