"""A link session's run log keeps the vehicle's STATUSTEXT and the commands sent, read by mcap.

MAVSDK is the vehicle: its ServerUtility sends the status texts, its TelemetryServer the
positions the log begins at, its ActionServer answers arming and modes. The log is read back
with the ``mcap`` library, as another tool would read it.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from mcap.reader import make_reader
from peers import free_udp_port, mavsdk_vehicle

from weed_core.link import LinkError
from weed_core.link.session import LinkSession
from weed_core.link.telemetry import TelemetryLog
from weed_core.runlog import McapRecorder

pytestmark = pytest.mark.slow


def _until(check: Callable[[], bool], timeout_s: float, what: str) -> None:
    deadline = time.monotonic() + timeout_s
    while not check():
        assert time.monotonic() < deadline, what
        time.sleep(0.05)


def _answer(session: LinkSession, name: str, mode: str | None = None) -> str | None:
    """Return the vehicle's answer to a command (None: it did not answer)."""
    try:
        return str(session.command(name, mode).result(10))
    except LinkError:
        return None


def _received(session: LinkSession, text: str) -> bool:
    """Whether the session has received a STATUSTEXT containing ``text``."""
    return any(e["kind"] == "statustext" and text in e["message"] for e in session.events)


def _events(path: Path) -> list[dict[str, Any]]:
    """The /events topic's foxglove.Log messages: name, level, text and data, in log order."""
    out = []
    with path.open("rb") as f:
        for _, channel, message in make_reader(f).iter_messages(topics=["/events"]):
            log = json.loads(message.data)
            text, _, data = log["message"].partition("\n")
            t = log["timestamp"]["sec"] + log["timestamp"]["nsec"] / 1e9
            out.append({"name": log["name"], "level": log["level"], "text": text, "t": t})
            out[-1]["data"] = json.loads(data) if data else {}
            assert channel.message_encoding == "json"
    return out


def test_the_session_log_keeps_the_vehicles_status_texts_and_our_commands(
    tmp_path: Path,
) -> None:
    from mavsdk.plugins.action_server import ActionServer
    from mavsdk.plugins.server_utility import ServerUtility, StatusTextType
    from mavsdk.plugins.telemetry_server import (
        Heading,
        Position,
        TelemetryServer,
        VelocityNed,
    )

    port = free_udp_port()
    path = tmp_path / "link.mcap"
    session = LinkSession(f"udpout:127.0.0.1:{port}", TelemetryLog(McapRecorder(path)))
    answers: dict[str, str | None] = {}
    try:
        with mavsdk_vehicle(port) as vehicle:
            sdk = vehicle.sdk
            _until(lambda: session.status == "connected", 15, "MAVSDK's heartbeat")
            _until(lambda: bool(sdk.get_systems()), 10, "MAVSDK sees our ground station")
            action = ActionServer(sdk.server_component())
            action.set_armable(False, False)
            texts = ServerUtility(sdk.get_systems()[0])
            # before the first position: kept, and written at the log's start
            texts.send_status_text(StatusTextType.WARNING, "PreArm: no position yet")
            # MAVSDK sends it from its own thread: the arm must follow its arrival, or the
            # order below is the race's, not the log's
            _until(lambda: _received(session, "PreArm"), 10, "the first status text")
            answers["arm refused"] = _answer(session, "arm")
            telemetry = TelemetryServer(sdk.server_component())
            here = Position(51.18, -2.03, 100.0, 0.0)
            for _ in range(5):
                telemetry.publish_position(here, VelocityNed(0.0, 0.0, 0.0), Heading(90.0))
                time.sleep(0.1)
            _until(lambda: session.log is not None and session.log.started, 10, "a position")
            action.set_armable(True, False)
            answers["arm"] = _answer(session, "arm")
            answers["mode"] = _answer(session, "mode", "AUTO")
            texts.send_status_text(StatusTextType.CRITICAL, "Mission: 1 WP")
            answers["start"] = _answer(session, "start")
            answers["pause"] = _answer(session, "pause")
            _until(lambda: _received(session, "Mission"), 10, "the second status text")
    finally:
        session.close()
    assert answers["arm refused"] == "MAV_RESULT_TEMPORARILY_REJECTED"
    assert answers["arm"] == "MAV_RESULT_ACCEPTED"
    events = _events(path)
    names = [e["name"] for e in events]
    assert names[0] == "mission_start" and names[-1] == "mission_end"
    texts_logged = [(e["text"], e["level"], e["data"]) for e in events if e["name"] == "statustext"]
    assert texts_logged == [
        ("PreArm: no position yet", 3, {"severity": "MAV_SEVERITY_WARNING"}),
        ("Mission: 1 WP", 5, {"severity": "MAV_SEVERITY_CRITICAL"}),
    ]
    sent = [(e["data"]["command"], e["data"]["mode"]) for e in events if e["name"] == "command"]
    assert sent == [
        ("arm", None),
        ("arm", None),
        ("mode", "AUTO"),
        ("start", None),
        ("pause", None),
    ]
    acks = [
        (e["data"]["command"], e["data"]["result"]) for e in events if e["name"] == "command_ack"
    ]
    assert acks == [
        ("arm", answers["arm refused"]),
        ("arm", answers["arm"]),
        ("mode", answers["mode"]),
        ("start", answers["start"]),
        ("pause", answers["pause"]),
    ]
    # what came before the first position opens the log, at its start, in order
    first = [(e["name"], e["text"], e["t"]) for e in events[1:4]]
    t0 = events[0]["t"]
    assert first == [
        ("statustext", "PreArm: no position yet", t0),
        ("command", "arm sent", t0),
        ("command_ack", f"arm: {answers['arm refused']}", t0),
    ]
    assert all(e["t"] > t0 for e in events[4:])
