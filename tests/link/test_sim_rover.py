"""``weed simulate --mavlink``: MAVSDK uploads a route and starts it, two ground stations watch.

MAVSDK (mission_raw upload and start, telemetry position) is the ground station on one
endpoint, pymavlink's ``mavutil`` a second one on another; the track both report must be the
simulator's own log, and the route flown the one MAVSDK uploaded (not the file's).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from peers import free_udp_port

from weed_core.geo import LocalFrame
from weed_core.mission.formats import load_mission
from weed_core.runlog import read_run

MISSIONS = Path(__file__).parents[2] / "missions"
pytestmark = pytest.mark.slow


def _rover(src: Path, *args: str) -> subprocess.Popen[str]:
    """Start ``weed simulate SRC --quiet --wait-upload ARGS``: our rover, waiting for a mission."""
    cmd = [sys.executable, "-m", "app.cli", "simulate", str(src), "--quiet", "--wait-upload"]
    return subprocess.Popen(
        [*cmd, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


@contextmanager
def _rover_on(src: Path, port: int, transport: str = "udp") -> Iterator[None]:
    """Our rover listening at PORT (``udpin``, or ``tcpin`` as SITL's 5760) for the block."""
    sim = _rover(src, "--mavlink", f"{transport}in:127.0.0.1:{port}")
    try:
        yield
    finally:
        sim.kill()
        sim.communicate(timeout=10)


@contextmanager
def _ground_station(port: int, transport: str = "udp") -> Iterator[Any]:
    """pymavlink as QGroundControl to PORT (``udpout`` or ``tcp``), once the rover answers."""
    os.environ["MAVLINK20"] = "1"
    from pymavlink import mavutil

    mav = mavutil.mavlink
    endpoint = f"udpout:127.0.0.1:{port}" if transport == "udp" else f"tcp:127.0.0.1:{port}"
    # a TCP connect is refused until the rover's process listens: pymavlink tries once a second
    gcs = mavutil.mavlink_connection(endpoint, source_system=255, source_component=190, retries=30)
    try:
        hb = None
        for _ in range(60):  # once a half second, as QGC does, until the rover is up
            gcs.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            hb = gcs.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
            if hb is not None:
                break
        assert hb is not None, "the rover never answered a heartbeat"
        assert (hb.get_srcSystem(), hb.get_srcComponent()) == (1, 1)
        yield gcs
    finally:
        gcs.close()


def _pymavlink_watcher(port: int, out: dict[str, Any], stop: threading.Event) -> None:
    """Listen on ``udpin`` as QGroundControl would; keep positions, reached items, texts."""
    os.environ["MAVLINK20"] = "1"
    from pymavlink import mavutil

    conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=254)
    while not stop.is_set():
        msg = conn.recv_match(blocking=True, timeout=0.2)
        if msg is None:
            continue
        kind = msg.get_type()
        out.setdefault(kind, 0)
        out[kind] += 1
        if kind == "GLOBAL_POSITION_INT":
            out.setdefault("positions", []).append((msg.time_boot_ms, msg.lat, msg.lon, msg.hdg))
        elif kind == "MISSION_ITEM_REACHED":
            out.setdefault("reached", []).append(msg.seq)
        elif kind == "HEARTBEAT":
            out["autopilot"], out["type"] = msg.autopilot, msg.type
    conn.close()


def test_mavsdk_uploads_and_starts_and_the_reported_track_is_the_log(tmp_path: Path) -> None:
    from mavsdk import ComponentType, Configuration, Mavsdk
    from mavsdk.plugins.mission_raw import MissionItem, MissionRaw
    from mavsdk.plugins.telemetry import Telemetry

    src = MISSIONS / "mod-qe1-road.mission.json"
    mission = load_mission(src)
    wps = mission.primary.waypoints
    # MAVSDK's route: home, then the file's second and first waypoint (not the file's order)
    route = [
        (mission.origin.lat, mission.origin.lon),
        (wps[1].lat, wps[1].lon),
        (wps[0].lat, wps[0].lon),
    ]
    p_sdk, p_mav = free_udp_port(), free_udp_port()
    log = tmp_path / "rover.mcap"
    seen: dict[str, Any] = {}
    stop = threading.Event()
    watcher = threading.Thread(target=_pymavlink_watcher, args=(p_mav, seen, stop), daemon=True)
    watcher.start()
    sim = _rover(
        src,
        "--json",
        "--mavlink",
        f"udpin:127.0.0.1:{p_sdk}",
        "--mavlink",
        f"udpout:127.0.0.1:{p_mav}",
        "--rate",
        "25",
        "--out",
        str(log),
    )
    sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    positions: list[tuple[float, float]] = []
    try:
        sdk.add_any_connection(f"udpout://127.0.0.1:{p_sdk}")
        system = sdk.first_autopilot(30.0)
        assert system is not None, "MAVSDK saw no autopilot heartbeat"
        telemetry = Telemetry(system)
        telemetry.subscribe_position(
            lambda p, _u: positions.append((p.latitude_deg, p.longitude_deg))
        )
        items = [
            MissionItem(
                seq=k,
                frame=0 if k == 0 else 3,
                command=16,
                current=int(k == 0),
                autocontinue=1,
                x=round(lat * 1e7),
                y=round(lon * 1e7),
                z=0.0,
                mission_type=0,
            )
            for k, (lat, lon) in enumerate(route)
        ]
        raw = MissionRaw(system)
        raw.upload_mission(items)
        # MAVSDK downloads back what our rover's vehicle side stored, item for item
        held = raw.download_mission()
        keys = [(i.seq, i.frame, i.command, i.x, i.y) for i in held]
        assert keys == [(i.seq, i.frame, i.command, i.x, i.y) for i in items]
        raw.start_mission()
        out, err = sim.communicate(timeout=240)
    finally:
        sdk.destroy()
        stop.set()
        watcher.join(timeout=5)
        if sim.poll() is None:
            sim.kill()
    assert sim.returncode == 0, err
    summary = json.loads(out)
    assert summary["status"] == "completed"
    run = read_run(log)
    assert run.info.mission is not None
    flown = run.info.mission["routes"][0]["waypoints"]
    flat = [v for w in flown for v in (w["lat"], w["lon"])]
    assert flat == pytest.approx([v for p in route[1:] for v in p], abs=1e-7)
    assert seen["reached"] == [1, 2]  # MISSION_ITEM_REACHED for each uploaded waypoint
    assert (seen["autopilot"], seen["type"]) == (3, 10)  # ArduPilot ground rover
    frame = LocalFrame(mission.origin.lat, mission.origin.lon)
    lat, lon = frame.to_geodetic_array(run.x_m, run.y_m)
    # pymavlink: every GLOBAL_POSITION_INT is the logged pose at its time_boot_ms
    got = np.array(seen["positions"], dtype=np.float64)
    waiting = got[got[:, 0] == 0]  # before the start the rover stands at home, clock at 0
    assert len(waiting) > 0 and np.all(waiting[:, 1] == round(mission.origin.lat * 1e7))
    got = got[got[:, 0] > 0]
    assert len(got) > 0.8 * len(run.t_s)
    k = np.searchsorted(np.round(run.t_s * 1000), got[:, 0])
    assert np.all(np.round(run.t_s[k] * 1000) == got[:, 0])
    east = (got[:, 2] / 1e7 - lon[k]) * 111_320 * np.cos(np.radians(lat[k]))
    north = (got[:, 1] / 1e7 - lat[k]) * 110_574
    assert np.max(np.hypot(east, north)) < 0.02  # 1e-7 deg is 1.1 cm
    # MAVSDK: each position it reports lies on the logged track
    sdk_ll = np.array(positions, dtype=np.float64)
    assert len(sdk_ll) > 50
    for p_lat, p_lon in sdk_ll[:: max(1, len(sdk_ll) // 200)]:
        d = np.hypot((lon - p_lon) * 111_320 * np.cos(np.radians(p_lat)), (lat - p_lat) * 110_574)
        assert d.min() < 0.02
    # and they reach the end of the route
    end = np.hypot((lon[-1] - sdk_ll[-1, 1]) * 70_000, (lat[-1] - sdk_ll[-1, 0]) * 110_574)
    assert end < 2.0


def test_our_rover_refuses_more_than_it_holds_and_serves_back_what_it_stored() -> None:
    from weed_core.link import TransferError, download_mission, upload_mission

    src = MISSIONS / "mod-qe1-road.mission.json"
    mission = load_mission(src)
    port = free_udp_port()
    with _rover_on(src, port):
        origin = mission.origin
        long_route = [{"lat": origin.lat + 1e-5 * k, "lon": origin.lon} for k in range(1, 800)]
        big = mission.model_copy(
            update={
                "routes": (
                    mission.primary.model_copy(
                        update={
                            "waypoints": tuple(
                                mission.primary.waypoints[0].model_copy(update=w)
                                for w in long_route
                            )
                        }
                    ),
                )
            }
        )
        with pytest.raises(TransferError, match="no room for 801 mission item"):
            upload_mission(f"udpout:127.0.0.1:{port}", big)
        up = upload_mission(f"udpout:127.0.0.1:{port}", mission)
        assert up.vehicle.convention == "ardupilot"  # from the rover's heartbeat
        down = download_mission(f"udpout:127.0.0.1:{port}")
    assert down.plan == up.plan
    got = [round(v, 7) for w in down.mission.primary.waypoints for v in (w.lat, w.lon)]
    assert got == [round(v, 7) for w in mission.primary.waypoints for v in (w.lat, w.lon)]


@pytest.mark.parametrize("transport", ["udp", "tcp"])
def test_a_qgroundcontrol_style_connect_gets_version_parameters_and_the_three_lists(
    transport: str,
) -> None:
    """pymavlink's mavutil walks what QGroundControl asks on connecting, message by message.

    Over UDP, and over TCP with the rover listening as ArduPilot's SITL does (``tcpin``).
    """
    from pymavlink import mavutil

    mav = mavutil.mavlink
    src = MISSIONS / "mod-qe2-technical.mission.json"  # scans, a geofence and a no-go area
    port = free_udp_port()
    with _rover_on(src, port, transport), _ground_station(port, transport) as gcs:
        gcs.mav.command_long_send(1, 1, mav.MAV_CMD_REQUEST_MESSAGE, 0, 148, 0, 0, 0, 0, 0, 0)
        ack = gcs.recv_match(type="COMMAND_ACK", blocking=True, timeout=5)
        version = gcs.recv_match(type="AUTOPILOT_VERSION", blocking=True, timeout=5)
        assert ack is not None and ack.result == mav.MAV_RESULT_ACCEPTED
        assert version is not None
        for cap in ("MISSION_INT", "MAVLINK2", "MISSION_FENCE", "MISSION_RALLY"):
            assert version.capabilities & getattr(mav, f"MAV_PROTOCOL_CAPABILITY_{cap}")
        gcs.mav.param_request_list_send(1, 1)
        params = {}
        while True:
            p = gcs.recv_match(type="PARAM_VALUE", blocking=True, timeout=3)
            assert p is not None, f"parameters stopped at {params}"
            params[p.param_id] = (p.param_value, p.param_index, p.param_count)
            if len(params) == p.param_count:
                break
        assert sorted(i for _, i, _ in params.values()) == list(range(len(params)))
        assert params["SYSID_THISMAV"][0] == 1.0
        counts = {}
        for kind in (0, 1, 2):
            gcs.mav.mission_request_list_send(1, 1, kind)
            count = gcs.recv_match(type="MISSION_COUNT", blocking=True, timeout=5)
            assert count is not None and count.mission_type == kind
            commands = []
            for seq in range(count.count):
                gcs.mav.mission_request_int_send(1, 1, seq, kind)
                item = gcs.recv_match(type="MISSION_ITEM_INT", blocking=True, timeout=5)
                assert item is not None and item.seq == seq and item.mission_type == kind
                commands.append(item.command)
            gcs.mav.mission_ack_send(1, 1, mav.MAV_MISSION_ACCEPTED, kind)
            counts[kind] = commands
    mission = load_mission(src)
    assert counts[0][0] == mav.MAV_CMD_NAV_WAYPOINT  # home, ArduPilot's item 0
    assert counts[0].count(mav.MAV_CMD_NAV_WAYPOINT) == 1 + len(mission.primary.waypoints)
    assert mav.MAV_CMD_NAV_SET_YAW_SPEED in counts[0]  # the scans, as turns in place
    assert set(counts[1]) <= {5001, 5002} and 5001 in counts[1]  # geofence and no-go polygons


def test_our_rover_asks_again_for_a_lost_item_then_gives_up_and_answers_legacy_requests() -> None:
    """A ground station that stops sending items mid-upload, and one speaking float items."""
    from pymavlink import mavutil

    mav = mavutil.mavlink
    src = MISSIONS / "mod-qe1-road.mission.json"
    mission = load_mission(src)
    port = free_udp_port()
    with _rover_on(src, port), _ground_station(port) as gcs:
        # the legacy float protocol: MISSION_REQUEST is answered with MISSION_ITEM
        gcs.mav.mission_request_send(1, 1, 0, 0)
        home = gcs.recv_match(type="MISSION_ITEM", blocking=True, timeout=5)
        assert home is not None and home.seq == 0
        assert home.x == pytest.approx(mission.origin.lat, abs=1e-6)
        # an upload of 3 items whose items never come: asked again, then refused with an error
        gcs.mav.mission_count_send(1, 1, 3, 0)
        asked, ack = 0, None
        while ack is None:
            msg = gcs.recv_match(
                type=["MISSION_REQUEST_INT", "MISSION_ACK"], blocking=True, timeout=15
            )
            assert msg is not None, "the rover neither asked again nor gave up"
            if msg.get_type() == "MISSION_ACK":
                ack = msg
            else:
                assert msg.seq == 0
                asked += 1
        assert asked == 6  # the first request and five more, 1.5 s apart
        assert ack.type == mav.MAV_MISSION_ERROR
        # and the mission it held is untouched
        gcs.mav.mission_request_list_send(1, 1, 0)
        count = gcs.recv_match(type="MISSION_COUNT", blocking=True, timeout=5)
        assert count is not None and count.count > 3
