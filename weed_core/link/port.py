"""A MAVLink connection as the transfer code sees it: send a message, receive one by a deadline.

Endpoints are written as pymavlink writes them: ``udpin:HOST:PORT`` (listen), ``udpout:HOST:PORT``
(send to), ``tcp:HOST:PORT``, ``tcpin:HOST:PORT`` or a serial device ``/dev/ttyUSB0,57600``.
pymavlink parses the bytes: garbage between frames is skipped by its parser, and a frame with a
bad checksum is dropped, so what reaches the transfer code is well-formed messages only.
"""

from __future__ import annotations

import ipaddress
import os
import re
import stat
import time
from dataclasses import dataclass
from typing import Any, Final, Protocol

os.environ.setdefault("MAVLINK20", "1")  # mission_type is a MAVLink 2 extension field

from pymavlink import mavutil

if getattr(mavutil.mavlink, "WIRE_PROTOCOL_VERSION", "2.0") != "2.0" and mavutil.mavlink20():
    # pymavlink was imported before MAVLINK20 was set (by a reader of WPL files, say): its
    # dialect module is MAVLink 1 while mavwp and mavutil now ask for MAVLink 2's fields.
    # Load the dialect again so the whole process agrees.
    mavutil.set_dialect(mavutil.current_dialect)

GCS_SYSTEM: Final = 255  # the ground station's system id, as QGroundControl uses
GCS_COMPONENT: Final = 190  # MAV_COMP_ID_MISSIONPLANNER
_NET = re.compile(r"^(udpin|udpout|udp|tcp|tcpin):([^:\s]+):(\d{1,5})$")
_SERIAL = re.compile(r"^(/dev/[\w./-]+|COM\d+)(?:,(\d{3,7}))?$")


class LinkError(Exception):
    """A link problem a person can act on: the message says what and where."""


def check_endpoint(endpoint: str) -> str:
    """Return ``endpoint`` if it is one pymavlink opens; raise LinkError naming what is wrong."""
    text = endpoint.strip()
    m = _NET.match(text)
    if m:
        if not 0 < int(m[3]) < 65536:
            raise LinkError(f"endpoint {endpoint!r}: port {m[3]} is not 1-65535")
        if m[2] != "localhost":
            try:
                ipaddress.IPv4Address(m[2])
            except ValueError:
                # An address, not a name: opening a link never waits on a DNS lookup.
                raise LinkError(
                    f"endpoint {endpoint[:80]!r}: the host must be an IPv4 address "
                    "(0.0.0.0 to listen on every interface) or localhost"
                ) from None
        return text
    serial = _SERIAL.match(text)
    if serial:
        _check_device(endpoint, serial[1])
        return text
    raise LinkError(
        f"endpoint {endpoint[:80]!r}: expected udpin:HOST:PORT, udpout:HOST:PORT, "
        "tcp:HOST:PORT or a serial device such as /dev/ttyUSB0,57600"
    )


def _check_device(endpoint: str, device: str) -> None:
    """Raise LinkError unless ``device`` is a character device under /dev (a serial port).

    pyserial opens what it is given read-write before it finds it is no terminal, so a path
    out of /dev (``/dev/../etc/passwd``) or to a plain file is refused before anything opens it.
    """
    if not device.startswith("/dev/"):
        return  # COM3: Windows names its ports, there is no path to check
    if ".." in device.split("/"):
        raise LinkError(f"endpoint {endpoint[:80]!r}: a serial device path stays under /dev")
    try:
        mode = os.stat(device).st_mode
    except OSError as exc:
        raise LinkError(f"endpoint {endpoint[:80]!r}: no device {device}: {exc.strerror}") from None
    if not stat.S_ISCHR(mode):
        raise LinkError(f"endpoint {endpoint[:80]!r}: {device} is not a serial (character) device")


@dataclass(frozen=True)
class Vehicle:
    """Who answered: ids and what its HEARTBEAT says it is."""

    system: int
    component: int
    autopilot: int  # MAV_AUTOPILOT: 3 ArduPilot, 12 PX4
    type: int  # MAV_TYPE: 10 ground rover

    @property
    def convention(self) -> str:
        """``ardupilot`` (home is mission item 0) or ``px4`` (no home item)."""
        return (
            "ardupilot" if self.autopilot == mavutil.mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA else "px4"
        )

    def as_dict(self) -> dict[str, Any]:
        """Return the vehicle as plain JSON data, with the names of its autopilot and type."""
        enums = mavutil.mavlink.enums
        autopilot = enums["MAV_AUTOPILOT"].get(self.autopilot)
        kind = enums["MAV_TYPE"].get(self.type)
        return {
            "system": self.system,
            "component": self.component,
            "autopilot": autopilot.name if autopilot else str(self.autopilot),
            "type": kind.name if kind else str(self.type),
            "convention": self.convention,
        }


class Port(Protocol):
    """A MAVLink connection: what the mission transfer needs of it."""

    system: int  # our own system id, to skip messages addressed to another ground station

    def send(self, msg: Any) -> None:
        """Send one message (a pymavlink ``MAVLink_message``)."""

    def recv(self, timeout_s: float) -> Any | None:
        """Return the next message, or None when ``timeout_s`` passes without one."""


class MavPort:
    """A pymavlink connection as a :class:`Port`, sending our heartbeat once a second.

    A vehicle answers the mission protocol to a ground station it has heard from; MAVSDK's
    vehicle side only learns our address (``udpin``) from what we send.
    """

    def __init__(self, endpoint: str, source_system: int = GCS_SYSTEM) -> None:
        self.endpoint = check_endpoint(endpoint)
        self.system = source_system
        try:
            self.conn: Any = mavutil.mavlink_connection(
                self.endpoint,
                source_system=source_system,
                source_component=GCS_COMPONENT,
                autoreconnect=True,
            )
        except (OSError, ValueError) as exc:
            raise LinkError(f"endpoint {endpoint!r}: cannot open: {exc}") from exc
        self._beat = 0.0

    def heartbeat(self) -> None:
        """Send our ground station heartbeat."""
        mav = mavutil.mavlink
        self.conn.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        self._beat = time.monotonic()

    def send(self, msg: Any) -> None:
        """Send one message."""
        self.conn.mav.send(msg)

    def recv(self, timeout_s: float) -> Any | None:
        """Return the next message, or None at the deadline (heartbeats keep going meanwhile)."""
        deadline = time.monotonic() + max(0.0, timeout_s)
        while True:
            now = time.monotonic()
            if now - self._beat >= 1.0:
                self.heartbeat()
            msg = self.conn.recv_match(blocking=True, timeout=min(0.2, max(0.0, deadline - now)))
            if msg is not None and msg.get_type() != "BAD_DATA":
                return msg
            if time.monotonic() >= deadline:
                return None

    def close(self) -> None:
        """Close the connection (a TCP link waiting to reconnect has no socket left to close)."""
        if getattr(self.conn, "port", True) is None:
            return
        self.conn.close()


def wait_vehicle(port: Port, timeout_s: float = 10.0) -> Vehicle:
    """Wait for a vehicle's HEARTBEAT (not a ground station's); raise LinkError at the deadline."""
    deadline = time.monotonic() + timeout_s
    while (left := deadline - time.monotonic()) > 0:
        msg = port.recv(left)
        if msg is None or msg.get_type() != "HEARTBEAT":
            continue
        if msg.type == mavutil.mavlink.MAV_TYPE_GCS:
            continue  # another ground station on the same link
        return Vehicle(msg.get_srcSystem(), msg.get_srcComponent(), msg.autopilot, msg.type)
    raise LinkError(f"no vehicle heartbeat within {timeout_s:g} s")
