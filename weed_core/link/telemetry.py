"""What a vehicle's telemetry says, kept up to date one message at a time, and its run log.

:class:`Telemetry` folds HEARTBEAT, GLOBAL_POSITION_INT, ATTITUDE, GPS_RAW_INT, SYS_STATUS,
MISSION_CURRENT and ESC_TELEMETRY_* into one plain snapshot (the JSON of
``GET /api/links/{id}``). Link quality is the share of the vehicle's messages that arrived,
from the gaps in MAVLink's per-sender sequence numbers over the last few hundred messages.

:class:`TelemetryLog` turns the same messages into one of our run logs (state samples, GPS
fixes, events) through any :class:`~weed_core.records.Recorder`, so a link session replays like
a simulated run. The log begins at the first position (its origin), or at the mission's origin
when one was uploaded; time is seconds since then. Its events: the vehicle's STATUSTEXT
(``statustext``, at the level its severity maps to), the items it reached, and what the session
notes (the commands sent and the vehicle's answers: ``command``, ``command_ack``); those from
before the first position are written at time 0, in order, up to :data:`EARLY_EVENTS`.
"""

from __future__ import annotations

import math
import time
from collections import deque
from typing import Any, Final

from weed_core.geo import LocalFrame
from weed_core.mission.model import FORMAT_NAME, FORMAT_VERSION
from weed_core.records import (
    DEBUG,
    ERROR,
    FATAL,
    INFO,
    WARNING,
    Event,
    EventKind,
    GpsFix,
    Recorder,
    RunHeader,
    StateSample,
)

ROVER_MODES: Final = {
    0: "MANUAL",
    1: "ACRO",
    3: "STEERING",
    4: "HOLD",
    5: "LOITER",
    6: "FOLLOW",
    7: "SIMPLE",
    10: "AUTO",
    11: "RTL",
    12: "SMART_RTL",
    15: "GUIDED",
}  # ArduPilot Rover custom modes
GPS_FIX: Final = {
    0: "no GPS",
    1: "no fix",
    2: "2D",
    3: "3D",
    4: "DGPS",
    5: "RTK float",
    6: "RTK fixed",
}
_QUALITY_WINDOW: Final = 256  # messages
EARLY_EVENTS: Final = 100  # events kept from before the log begins (the first position)
# MAV_SEVERITY (0 emergency .. 7 debug) as foxglove.Log levels (1 debug .. 5 fatal)
LEVEL_OF_SEVERITY: Final = {0: FATAL, 1: FATAL, 2: FATAL, 3: ERROR, 4: WARNING, 5: INFO, 6: INFO}


class Telemetry:
    """The latest of each telemetry message, as a JSON-ready snapshot."""

    def __init__(self, vehicle_system: int | None = None) -> None:
        self.system = vehicle_system
        self.last_heartbeat = 0.0  # monotonic
        self.snapshot: dict[str, Any] = {
            "heartbeat_age_s": None,
            "type": None,
            "autopilot": None,
            "mode": None,
            "armed": None,
            "gps_fix": None,
            "satellites": None,
            "battery_v": None,
            "battery_pct": None,
            "link_quality": None,
            "lat": None,
            "lon": None,
            "heading_deg": None,
            "speed_mps": None,
            "mission_seq": None,
            "mission_total": None,
            "driver_temps_c": None,
            "messages": 0,
        }
        self._seq: int | None = None
        self._gaps: deque[int] = deque(maxlen=_QUALITY_WINDOW)

    def observe(self, msg: Any) -> bool:
        """Fold one message in; return True when it came from the vehicle."""
        if self.system is not None and msg.get_srcSystem() != self.system:
            return False
        kind = msg.get_type()
        s = self.snapshot
        s["messages"] += 1
        self._quality(msg)
        if kind == "HEARTBEAT":
            from pymavlink import mavutil

            mav = mavutil.mavlink
            if msg.type == mav.MAV_TYPE_GCS:
                return False
            self.last_heartbeat = time.monotonic()
            autopilot = mav.enums["MAV_AUTOPILOT"].get(msg.autopilot)
            vtype = mav.enums["MAV_TYPE"].get(msg.type)
            s["autopilot"] = autopilot.name if autopilot else msg.autopilot
            s["type"] = vtype.name if vtype else msg.type
            s["armed"] = bool(msg.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)
            if msg.autopilot == mav.MAV_AUTOPILOT_ARDUPILOTMEGA:
                s["mode"] = ROVER_MODES.get(msg.custom_mode, str(msg.custom_mode))
            else:
                s["mode"] = str(msg.custom_mode)
        elif kind == "GLOBAL_POSITION_INT":
            s["lat"], s["lon"] = msg.lat / 1e7, msg.lon / 1e7
            if msg.hdg != 65535:
                s["heading_deg"] = msg.hdg / 100.0
            s["speed_mps"] = round(math.hypot(msg.vx, msg.vy) / 100.0, 3)
        elif kind == "GPS_RAW_INT":
            s["gps_fix"] = GPS_FIX.get(msg.fix_type, str(msg.fix_type))
            s["satellites"] = None if msg.satellites_visible == 255 else msg.satellites_visible
        elif kind == "SYS_STATUS":
            s["battery_v"] = None if msg.voltage_battery == 65535 else msg.voltage_battery / 1000
            s["battery_pct"] = None if msg.battery_remaining < 0 else msg.battery_remaining
        elif kind == "MISSION_CURRENT":
            s["mission_seq"], s["mission_total"] = msg.seq, getattr(msg, "total", None)
        elif kind in ("ESC_TELEMETRY_1_TO_4", "ESC_TELEMETRY_5_TO_8"):
            temps = list(s["driver_temps_c"] or [None] * 8)
            base = 0 if kind.endswith("1_TO_4") else 4
            temps[base : base + 4] = list(msg.temperature)
            s["driver_temps_c"] = temps[:6]
        return True

    def _quality(self, msg: Any) -> None:
        seq = msg.get_seq()
        if self._seq is not None:
            gap = (seq - self._seq - 1) % 256
            self._gaps.append(gap if gap < 128 else 0)  # a repeat or reorder is not a loss
        self._seq = seq
        n = len(self._gaps)
        if n:
            lost = sum(self._gaps)
            self.snapshot["link_quality"] = round(n / (n + lost), 3)

    def view(self) -> dict[str, Any]:
        """Return the snapshot with the heartbeat's age filled in."""
        out = dict(self.snapshot)
        if self.last_heartbeat:
            out["heartbeat_age_s"] = round(time.monotonic() - self.last_heartbeat, 2)
        return out


class TelemetryLog:
    """Write a vehicle's telemetry as one of our run logs through ``recorder``."""

    def __init__(self, recorder: Recorder, mission: dict[str, Any] | None = None) -> None:
        self.recorder = recorder
        self.mission = mission
        self.frame: LocalFrame | None = None
        self.t0 = 0.0
        self.yaw = math.nan  # ENU, from ATTITUDE
        self.w = math.nan
        self.temps = (math.nan,) * 6
        self.states = 0
        self.started = False
        self.ended = False
        self.early: deque[Event] = deque(maxlen=EARLY_EVENTS)

    def _begin(self, lat: float, lon: float) -> None:
        mission = self.mission or _placeholder_mission(lat, lon)
        origin = mission["origin"]
        self.frame = LocalFrame(origin["lat"], origin["lon"])
        self.t0 = time.monotonic()
        self.recorder.begin(
            RunHeader(
                mission=mission,
                robot_config={},
                seed=0,
                origin_lat=origin["lat"],
                origin_lon=origin["lon"],
                source="mavlink-link",
            )
        )
        self.started = True
        self.recorder.event(Event(0.0, "mission_start", "link session started", INFO, {}))
        while self.early:
            self.recorder.event(self.early.popleft())

    def note(self, kind: EventKind, message: str, level: int = INFO, **data: Any) -> None:
        """Record an event of the session now (at time 0 while the log has not begun)."""
        if self.ended:
            return
        event = Event(self.now() if self.started else 0.0, kind, message, level, data)
        if self.started:
            self.recorder.event(event)
        else:
            self.early.append(event)

    def now(self) -> float:
        """Seconds since the log began."""
        return round(time.monotonic() - self.t0, 6)

    def observe(self, msg: Any) -> None:
        """Record what ``msg`` says (positions become states and GPS fixes)."""
        if self.ended:
            return
        kind = msg.get_type()
        if kind == "ATTITUDE":
            self.yaw = (math.pi / 2 - msg.yaw + math.pi) % (2 * math.pi) - math.pi
            self.w = -msg.yawspeed
        elif kind in ("ESC_TELEMETRY_1_TO_4", "ESC_TELEMETRY_5_TO_8"):
            temps = [*self.temps, math.nan, math.nan]
            base = 0 if kind.endswith("1_TO_4") else 4
            temps[base : base + 4] = [float(v) for v in msg.temperature]
            self.temps = (temps[0], temps[1], temps[2], temps[3], temps[4], temps[5])
        elif kind == "GLOBAL_POSITION_INT":
            lat, lon = msg.lat / 1e7, msg.lon / 1e7
            if not self.started:
                self._begin(lat, lon)
            assert self.frame is not None
            x, y = self.frame.to_local(lat, lon)
            t = self.now()
            yaw = self.yaw if math.isfinite(self.yaw) else math.radians(90 - msg.hdg / 100)
            # ground speed north/east into the body frame (+x forward, +y left)
            vn, ve = msg.vx / 100.0, msg.vy / 100.0
            c, s = math.cos(yaw), math.sin(yaw)
            vx, vy = ve * c + vn * s, -ve * s + vn * c
            zero3 = (0.0, 0.0, 0.0)
            self.recorder.state(
                StateSample(
                    t,
                    x,
                    y,
                    yaw,
                    x,
                    y,
                    yaw,
                    vx,
                    vy,
                    self.w if math.isfinite(self.w) else 0.0,
                    zero3,
                    zero3,
                    (math.nan,) * 6,
                    self.temps,
                    1.0,
                    1.0,
                    0.0,
                    0,
                    "link",
                )
            )
            self.recorder.gps(GpsFix(t, lat, lon, x, y, math.nan))
            self.states += 1
        elif kind == "STATUSTEXT":
            from pymavlink import mavutil

            severity = mavutil.mavlink.enums["MAV_SEVERITY"].get(msg.severity)
            name = severity.name if severity else str(msg.severity)
            level = LEVEL_OF_SEVERITY.get(msg.severity, DEBUG)
            self.note("statustext", str(msg.text), level, severity=name)
        elif kind == "MISSION_ITEM_REACHED" and self.started:
            self.recorder.event(
                Event(
                    self.now(),
                    "waypoint_reached",
                    f"reached mission item {msg.seq}",
                    INFO,
                    {"route": "primary", "seq": msg.seq},
                )
            )

    def end(self, summary: dict[str, Any]) -> None:
        """Close the log with ``summary`` (nothing to close when no position ever came)."""
        if self.ended:
            return
        self.ended = True
        if self.started:
            self.recorder.event(Event(self.now(), "mission_end", "link session ended", INFO, {}))
            self.recorder.end({**summary, "states": self.states})


def _placeholder_mission(lat: float, lon: float) -> dict[str, Any]:
    """A mission of one point where the vehicle was first seen, for a log with no plan."""
    return {
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION,
        "name": "link session",
        "origin": {"lat": lat, "lon": lon},
        "routes": [{"id": "primary", "waypoints": [{"lat": lat, "lon": lon}]}],
    }
