"""Our simulator as a MAVLink rover: a ground station can upload to it, start it and watch it.

The rover is system 1, component 1, and says it is an ArduPilot ground rover (HEARTBEAT
autopilot 3, type 10) with ArduPilot Rover's mode numbers (HOLD 4, AUTO 10), so ground
stations show its modes and use ArduPilot's mission conventions (home as item 0). It sends
HEARTBEAT and SYS_STATUS once a wall second, GLOBAL_POSITION_INT and ATTITUDE at every state
sample (10 a simulated second), MISSION_CURRENT at each change and once a second,
MISSION_ITEM_REACHED at each primary-route waypoint, STATUSTEXT for the simulator's events and
ESC_TELEMETRY_1_TO_4 / 5_TO_8 with the six drivers' temperatures; it answers
AUTOPILOT_VERSION requests and the parameter protocol (:mod:`.rover_info`).

The simulator drives the clock: :class:`MavRover` is a run :class:`Recorder` whose ``state``
waits until the wall clock has caught up with simulated time at ``rate`` simulated seconds per
wall second, and holds the run while the mode is HOLD (a pause). The MAVLink I/O (commands,
the mission protocol) runs in a thread of its own.
"""

from __future__ import annotations

import contextlib
import math
import threading
import time
from typing import Any, Final

from weed_core.geo import LocalFrame
from weed_core.link.items import WireItem, WirePlan, mission_to_wire, wire_to_mission
from weed_core.link.mission_server import MissionServer
from weed_core.link.port import check_endpoint
from weed_core.link.rover_info import RoverInfo
from weed_core.mission.formats._common import Change
from weed_core.mission.model import Mission
from weed_core.records import (
    CameraFrame,
    CompassReading,
    Event,
    GpsFix,
    Recorder,
    RunHeader,
    SonarReading,
    StateSample,
)
from weed_core.sim.runner import effective_config

SYSTEM: Final = 1
COMPONENT: Final = 1
MODE_HOLD: Final = 4  # ArduPilot Rover custom modes
MODE_AUTO: Final = 10
_NAV: Final = {16, 19, 82}
GPS_SATELLITES: Final = 12  # reported with every fix; the simulator models no constellation
_SEVERITY: Final = {1: 7, 2: 6, 3: 4, 4: 3, 5: 2}  # foxglove.Log level -> MAV_SEVERITY


def _mav() -> Any:
    from pymavlink import mavutil  # after weed_core.link.port has asked for MAVLink 2

    return mavutil.mavlink


class MavRover:
    """The link side of a simulated rover, and the pacing recorder of its run."""

    def __init__(
        self,
        endpoints: list[str],
        mission: Mission,
        rate: float = 1.0,
        inner: Recorder | None = None,
    ) -> None:
        from pymavlink import mavutil

        self.mission = mission
        self.rate = rate
        self.inner = inner
        self.frame = LocalFrame(mission.origin.lat, mission.origin.lon)
        self.conns = [
            mavutil.mavlink_connection(
                check_endpoint(e), source_system=SYSTEM, source_component=COMPONENT
            )
            for e in endpoints
        ]
        self.lock = threading.Lock()
        self.mode = MODE_HOLD
        self.armed = False
        self.started = threading.Event()
        self.uploaded = threading.Event()
        self.stop = threading.Event()
        self.notes: list[Change] = []
        plan, _ = mission_to_wire(mission, "ardupilot")
        self.plan = plan
        self.primary_id = mission.primary.id
        self.server = MissionServer(SYSTEM, self.send, self._stored)
        self.info = RoverInfo(self.send, effective_config(mission, None))
        self.server.lists = {0: plan.mission, 1: plan.fence, 2: plan.rally}
        self.current = 0
        self.state_code = 2  # MISSION_STATE_NOT_STARTED
        self.t0_wall = 0.0
        self.paused_s = 0.0
        self.last: StateSample | None = None
        self.thread = threading.Thread(target=self._io, name="mavlink-rover", daemon=True)

    # --- sending ---------------------------------------------------------------------------
    def send(self, msg: Any) -> None:
        """Send one message to every endpoint (a ground station not yet heard is skipped)."""
        with self.lock:
            for conn in self.conns:
                # no ground station there yet (udpin), or it went away: the next one will do
                with contextlib.suppress(OSError):
                    conn.mav.send(msg)

    def _heartbeat(self) -> None:
        mav = _mav()
        base = mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        if self.armed:
            base |= mav.MAV_MODE_FLAG_SAFETY_ARMED
        if self.mode == MODE_AUTO:
            base |= mav.MAV_MODE_FLAG_AUTO_ENABLED
        status = mav.MAV_STATE_ACTIVE if self.armed else mav.MAV_STATE_STANDBY
        self.send(
            mav.MAVLink_heartbeat_message(
                mav.MAV_TYPE_GROUND_ROVER,
                mav.MAV_AUTOPILOT_ARDUPILOTMEGA,
                base,
                self.mode,
                status,
                3,
            )
        )

    def _sys_status(self) -> None:
        mav = _mav()
        sensors = (
            mav.MAV_SYS_STATUS_SENSOR_3D_GYRO
            | mav.MAV_SYS_STATUS_SENSOR_3D_MAG
            | mav.MAV_SYS_STATUS_SENSOR_GPS
        )
        # no battery model: voltage and remaining "unknown" as MAVLink spells them
        self.send(
            mav.MAVLink_sys_status_message(
                sensors, sensors, sensors, 100, 65535, -1, -1, 0, 0, 0, 0, 0, 0
            )
        )

    def _mission_current(self) -> None:
        total = len(self.server.lists[0])
        mav = _mav()
        self.send(
            mav.MAVLink_mission_current_message(
                self.current, total, self.state_code, 1 if self.mode == MODE_AUTO else 0
            )
        )

    def _temps(self) -> None:
        s = self.last
        if s is None:
            return
        mav = _mav()
        temps = [max(0, min(255, round(t))) for t in s.driver_temps_c] + [0, 0]
        zero4 = [0, 0, 0, 0]
        self.send(
            mav.MAVLink_esc_telemetry_1_to_4_message(temps[:4], zero4, zero4, zero4, zero4, zero4)
        )
        self.send(
            mav.MAVLink_esc_telemetry_5_to_8_message(temps[4:8], zero4, zero4, zero4, zero4, zero4)
        )

    # --- receiving -------------------------------------------------------------------------
    def _io(self) -> None:
        beat = 0.0
        while not self.stop.is_set():
            now = time.monotonic()
            if now - beat >= 1.0:
                beat = now
                self._heartbeat()
                self._sys_status()
                self._mission_current()
                self._temps()
                if self.last is None or self.state_code != 3:
                    self._idle_position()
            got = False
            for conn in self.conns:
                try:
                    msg = conn.recv_match(blocking=False)
                except OSError:
                    msg = None
                if msg is not None:
                    got = True
                    self._handle(msg)
            self.server.poll()
            if not got:
                time.sleep(0.002)

    def _handle(self, msg: Any) -> None:
        name = msg.get_type()
        if name.startswith("MISSION_"):
            self.server.handle(msg)
        elif name == "COMMAND_LONG" and msg.target_system in (0, SYSTEM):
            result = self._command(int(msg.command), msg)
            mav = _mav()
            self.send(
                mav.MAVLink_command_ack_message(
                    msg.command, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()
                )
            )
            self.info.flush()
        elif name.startswith("PARAM_") and getattr(msg, "target_system", 0) in (0, SYSTEM):
            self.info.handle(msg)
        elif name == "SET_MODE" and msg.target_system == SYSTEM:
            self._set_mode(int(msg.custom_mode))

    def _command(self, command: int, msg: Any) -> int:
        mav = _mav()
        if command == mav.MAV_CMD_COMPONENT_ARM_DISARM:
            self.armed = msg.param1 >= 0.5
            self.status_text(f"{'Armed' if self.armed else 'Disarmed'}", 6)
            return int(mav.MAV_RESULT_ACCEPTED)
        if command == mav.MAV_CMD_DO_SET_MODE:
            return self._set_mode(int(msg.param2))
        if command == mav.MAV_CMD_MISSION_START:
            return self._set_mode(MODE_AUTO)
        if command == mav.MAV_CMD_DO_PAUSE_CONTINUE:
            return self._set_mode(MODE_AUTO if msg.param1 >= 0.5 else MODE_HOLD)
        answered = self.info.request(command, msg)
        return int(mav.MAV_RESULT_UNSUPPORTED) if answered is None else answered

    def _set_mode(self, mode: int) -> int:
        mav = _mav()
        if mode not in (MODE_AUTO, MODE_HOLD):
            return int(mav.MAV_RESULT_UNSUPPORTED)
        if mode == MODE_AUTO and len(self.server.lists[0]) < 2:
            self.status_text("No mission to start", 4)
            return int(mav.MAV_RESULT_DENIED)
        self.mode = mode
        if mode == MODE_AUTO:
            self.started.set()
        self._heartbeat()
        return int(mav.MAV_RESULT_ACCEPTED)

    def _stored(self, kind: int, items: tuple[WireItem, ...]) -> None:
        if kind == 0:
            self.uploaded.set()
        self.status_text(f"{('Mission', 'Fence', 'Rally')[kind]} received: {len(items)} items", 6)

    def status_text(self, text: str, severity: int) -> None:
        """Send a STATUSTEXT (MAVLink's 50 characters; a longer text is cut there)."""
        self.send(_mav().MAVLink_statustext_message(severity, text[:50].encode()))

    # --- the run ---------------------------------------------------------------------------
    def start(self) -> None:
        """Start the I/O thread."""
        self.thread.start()

    def wait_start(self, timeout_s: float | None = None) -> bool:
        """Wait for a mission start (MISSION_START or mode AUTO); True when it came."""
        return self.started.wait(timeout_s)

    def mission_to_run(self) -> Mission:
        """Return the mission to simulate: the file's, with the route and fences uploaded."""
        if not self.uploaded.is_set():
            return self.mission
        lists = self.server.lists
        plan = WirePlan(lists[0], lists[1], lists[2])
        self.plan = plan
        got = wire_to_mission(plan, "ardupilot", self.notes)  # MissionError: a broken upload
        update: dict[str, Any] = {"routes": got.routes}
        if lists[1]:
            update.update({"geofence": got.geofence, "nogo": got.nogo})
        run = self.mission.model_copy(update=update)
        self.primary_id = run.primary.id
        return run

    def _nav_seq(self, index: int) -> int:
        """Return the mission item of primary waypoint ``index`` (home is item 0)."""
        nav = [it.seq for it in self.plan.mission[1:] if it.command in _NAV]
        return nav[index] if 0 <= index < len(nav) else self.current

    def close(self) -> None:
        """Stop the I/O thread and close the connections."""
        self.stop.set()
        if self.thread.is_alive():
            self.thread.join(timeout=2)
        for conn in self.conns:
            conn.close()

    # --- Recorder --------------------------------------------------------------------------
    def begin(self, header: RunHeader) -> None:
        """Start the clock and pass the run on."""
        self.t0_wall = time.monotonic()
        self.mode = MODE_AUTO
        self.state_code = 3  # MISSION_STATE_ACTIVE
        self.current = self._nav_seq(0)
        if self.inner is not None:
            self.inner.begin(header)

    def state(self, s: StateSample) -> None:
        """Wait for the wall clock (and while on HOLD), then send position and attitude."""
        while self.mode == MODE_HOLD and not self.stop.is_set():
            time.sleep(0.02)
            self.paused_s += 0.02
        target = self.t0_wall + self.paused_s + s.t_s / self.rate
        delay = target - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        self.last = s
        if self.inner is not None:
            self.inner.state(s)
        self._position(s)

    def _position(self, s: StateSample) -> None:
        mav = _mav()
        lat, lon = self.frame.to_geodetic(s.x_m, s.y_m)
        c, sn = math.cos(s.yaw_rad), math.sin(s.yaw_rad)
        ve = s.vx_mps * c - s.vy_mps * sn  # body to ENU
        vn = s.vx_mps * sn + s.vy_mps * c
        yaw_ned = (math.pi / 2 - s.yaw_rad + math.pi) % (2 * math.pi) - math.pi
        hdg = round(math.degrees(yaw_ned) % 360.0 * 100) % 36000
        ms = round(s.t_s * 1000)
        self.send(
            mav.MAVLink_global_position_int_message(
                ms,
                round(lat * 1e7),
                round(lon * 1e7),
                0,
                0,
                round(vn * 100),
                round(ve * 100),
                0,
                hdg,
            )
        )
        self.send(mav.MAVLink_attitude_message(ms, 0.0, 0.0, yaw_ned, 0.0, 0.0, -s.w_radps))

    def _idle_position(self) -> None:
        """Report where the rover stands while no run moves it (a vehicle always reports it)."""
        s = self.last
        if s is not None:
            self._position(s)
            return
        mav = _mav()
        o = self.mission.origin
        # The simulated vehicle's clock is the run's: it stands at 0 until the run starts, so
        # every time_boot_ms is a time of the run's log (where t = 0 is this same origin).
        ms = 0
        self.send(
            mav.MAVLink_global_position_int_message(
                ms, round(o.lat * 1e7), round(o.lon * 1e7), 0, 0, 0, 0, 0, 65535
            )
        )
        self._gps_raw(ms * 1000, o.lat, o.lon)

    def _gps_raw(self, usec: int, lat: float, lon: float) -> None:
        mav = _mav()
        self.send(
            mav.MAVLink_gps_raw_int_message(
                usec,
                3,
                round(lat * 1e7),
                round(lon * 1e7),
                0,
                65535,
                65535,
                65535,
                65535,
                GPS_SATELLITES,
            )
        )

    def gps(self, f: GpsFix) -> None:
        """Send the fix as GPS_RAW_INT (a 3D fix) and pass it on."""
        self._gps_raw(round(f.t_s * 1e6), f.lat, f.lon)
        if self.inner is not None:
            self.inner.gps(f)

    def compass(self, c: CompassReading) -> None:
        """Pass the reading on."""
        if self.inner is not None:
            self.inner.compass(c)

    def sonar(self, r: SonarReading) -> None:
        """Pass the ranging on."""
        if self.inner is not None:
            self.inner.sonar(r)

    def camera(self, f: CameraFrame) -> None:
        """Pass the frame on."""
        if self.inner is not None:
            self.inner.camera(f)

    def event(self, e: Event) -> None:
        """Send the event as STATUSTEXT; a primary waypoint also as MISSION_ITEM_REACHED."""
        if self.inner is not None:
            self.inner.event(e)
        if e.kind in ("scan_frame",):
            return  # many a scan; the log has them
        self.status_text(e.message, _SEVERITY.get(e.level, 6))
        if e.kind == "waypoint_reached" and e.data.get("route") == self.primary_id:
            index = int(e.data.get("index", -1))
            seq = self._nav_seq(index)
            self.send(_mav().MAVLink_mission_item_reached_message(seq))
            self.current = self._nav_seq(index + 1) if index + 1 < self._nav_count() else seq
            self._mission_current()

    def _nav_count(self) -> int:
        return sum(1 for it in self.plan.mission[1:] if it.command in _NAV)

    def end(self, summary: dict[str, Any]) -> None:
        """Report the end of the mission and pass the summary on."""
        self.state_code = 5 if summary.get("status") == "completed" else 4  # COMPLETE / PAUSED
        self.mode = MODE_HOLD
        self._mission_current()
        self._heartbeat()
        if self.inner is not None:
            self.inner.end(summary)
