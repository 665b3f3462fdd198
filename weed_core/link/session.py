"""A live link to one vehicle: its own thread reads telemetry, runs transfers and commands.

Everything that touches the connection happens in the session's thread, so a slow or hostile
vehicle never blocks the caller: :meth:`LinkSession.submit` queues a job (upload, download,
command) and returns a future. Status: ``connecting`` until the first vehicle heartbeat,
``connected``, ``lost`` when no heartbeat came for :data:`LOST_AFTER_S` (the session keeps
listening and sending its own heartbeat, so a vehicle that comes back is ``connected`` again;
for a TCP endpoint pymavlink reconnects).

Commands are the ones a rover's ground station needs, each as COMMAND_LONG answered by
COMMAND_ACK: ``arm``, ``disarm``, ``mode`` (AUTO or HOLD, ArduPilot Rover's numbers), ``start``
(MAV_CMD_MISSION_START) and ``pause`` (HOLD). Each is an event of the session and of its run
log (``command`` when sent, ``command_ack`` with the vehicle's answer or none), beside the
vehicle's STATUSTEXT (see :class:`~weed_core.link.telemetry.TelemetryLog`).
"""

from __future__ import annotations

import queue
import threading
import time
from collections import deque
from collections.abc import Callable
from concurrent.futures import Future
from typing import Any, Final

from weed_core.link import Downloaded, Uploaded, download_from, upload_to
from weed_core.link.items import WirePlan
from weed_core.link.port import LinkError, MavPort, Vehicle
from weed_core.link.telemetry import Telemetry, TelemetryLog
from weed_core.mission.model import Mission
from weed_core.records import INFO, WARNING, EventKind

LOST_AFTER_S: Final = 3.0
COMMAND_TIMEOUT_S: Final = 3.0
EVENTS_KEPT: Final = 500
MODES: Final = {"AUTO": 10, "HOLD": 4}
NAV_COMMANDS: Final = {16, 19, 82}  # the items that are waypoints of the route


class _SessionPort:
    """The session's connection as a transfer Port: every message read also updates telemetry."""

    def __init__(self, session: LinkSession) -> None:
        self.session = session
        self.system = session.port.system

    def send(self, msg: Any) -> None:
        self.session.port.send(msg)

    def recv(self, timeout_s: float) -> Any | None:
        msg = self.session.port.recv(timeout_s)
        if msg is not None:
            self.session.observe(msg)
        return msg


class LinkSession:
    """One endpoint: status, vehicle, telemetry, events; jobs run in its thread."""

    def __init__(self, endpoint: str, log: TelemetryLog | None = None) -> None:
        self.endpoint = endpoint
        self.port = MavPort(endpoint)
        self.telemetry = Telemetry()
        self.log = log
        self.vehicle: Vehicle | None = None
        self.waypoint_of_seq: dict[int, int] = {}
        self.status = "connecting"
        self.events: deque[dict[str, Any]] = deque(maxlen=EVENTS_KEPT)
        self.event_count = 0
        self.jobs: queue.Queue[tuple[Callable[[], Any], Future[Any]]] = queue.Queue(maxsize=16)
        self.stop = threading.Event()
        self.changed = threading.Condition()
        self.thread = threading.Thread(target=self._run, name=f"link {endpoint}", daemon=True)
        self.thread.start()

    # --- the thread ---------------------------------------------------------------------------
    def _run(self) -> None:
        self.port.heartbeat()
        while not self.stop.is_set():
            try:
                job, future = self.jobs.get_nowait()
            except queue.Empty:
                try:
                    msg = self.port.recv(0.1)
                except OSError as exc:  # the socket refused or the device went away
                    self.add_event("error", f"link read failed: {exc}; retrying")
                    self.stop.wait(0.5)
                    msg = None
                if msg is not None:
                    self.observe(msg)
                self._check_lost()
                continue
            if future.set_running_or_notify_cancel():
                try:
                    future.set_result(job())
                except BaseException as exc:  # the caller sees it through the future
                    future.set_exception(exc)
        self.port.close()

    def _check_lost(self) -> None:
        beat = self.telemetry.last_heartbeat
        if self.status == "connected" and time.monotonic() - beat > LOST_AFTER_S:
            self.status = "lost"
            self.add_event("lost", f"no heartbeat for {LOST_AFTER_S:g} s; listening again")

    def observe(self, msg: Any) -> None:
        """Fold one message into telemetry, the log and the events."""
        if msg.get_type() == "HEARTBEAT" and self.vehicle is None and msg.type != 6:
            self.vehicle = Vehicle(
                msg.get_srcSystem(), msg.get_srcComponent(), msg.autopilot, msg.type
            )
            self.telemetry.system = self.vehicle.system
        if not self.telemetry.observe(msg):
            return
        if msg.get_type() == "HEARTBEAT" and self.status != "connected":
            again = self.status == "lost"
            self.status = "connected"
            self.add_event("connected", "vehicle heartbeat again" if again else "vehicle found")
        if self.log is not None:
            self.log.observe(msg)
        kind = msg.get_type()
        if kind == "STATUSTEXT":
            self.add_event("statustext", str(msg.text), severity=int(msg.severity))
        elif kind == "MISSION_ITEM_REACHED":
            self.add_event("reached", f"reached mission item {msg.seq}", seq=int(msg.seq))
        with self.changed:
            self.changed.notify_all()

    def add_event(self, kind: str, message: str, **data: Any) -> None:
        """Keep an event for the API (the last :data:`EVENTS_KEPT`)."""
        self.event_count += 1
        self.events.append(
            {"n": self.event_count, "t": time.time(), "kind": kind, "message": message, **data}
        )
        with self.changed:
            self.changed.notify_all()

    # --- jobs ---------------------------------------------------------------------------------
    def submit(self, job: Callable[[_SessionPort, Vehicle], Any]) -> Future[Any]:
        """Queue ``job(port, vehicle)`` for the session's thread; LinkError when it cannot run."""
        if self.vehicle is None or self.status != "connected":
            raise LinkError(f"the link is {self.status}: no vehicle to talk to")
        vehicle = self.vehicle
        future: Future[Any] = Future()
        port = _SessionPort(self)
        try:
            self.jobs.put_nowait((lambda: job(port, vehicle), future))
        except queue.Full:
            raise LinkError("the link is busy (16 requests waiting); try again") from None
        return future

    def upload(self, mission: Mission, capacity: int | None = None) -> Future[Uploaded]:
        """Upload ``mission``; once accepted, MISSION_CURRENT is also told as a waypoint index."""

        def run(port: _SessionPort, vehicle: Vehicle) -> Uploaded:
            done = upload_to(port, vehicle, mission, capacity=capacity)
            self._learn(done.plan, vehicle)
            read = ""
            if done.verified:  # the vehicle's final ack of these was lost; read back equal
                read = f" ({', '.join(done.verified)}: ack lost, read back equal)"
            self.add_event("upload", f"{len(done.plan.mission)} mission items accepted{read}")
            return done

        return self.submit(run)

    def download(self) -> Future[Downloaded]:
        """Download what the vehicle holds (and learn its waypoints' item numbers)."""

        def run(port: _SessionPort, vehicle: Vehicle) -> Downloaded:
            got = download_from(port, vehicle)
            self._learn(got.plan, vehicle)
            return got

        return self.submit(run)

    def _learn(self, plan: WirePlan, vehicle: Vehicle) -> None:
        """Map mission item numbers to primary-route waypoint indexes (home is not one)."""
        first = 1 if vehicle.convention == "ardupilot" else 0
        nav = [it.seq for it in plan.mission[first:] if it.command in NAV_COMMANDS]
        self.waypoint_of_seq = {seq: k for k, seq in enumerate(nav)}

    def command(self, name: str, mode: str | None = None) -> Future[Any]:
        """Send a command (arm, disarm, mode, start, pause); the future holds its MAV_RESULT."""
        from pymavlink import mavutil

        mav = mavutil.mavlink
        if name == "arm":
            cmd, params = mav.MAV_CMD_COMPONENT_ARM_DISARM, [1.0]
        elif name == "disarm":
            cmd, params = mav.MAV_CMD_COMPONENT_ARM_DISARM, [0.0]
        elif name in ("mode", "pause"):
            wanted = "HOLD" if name == "pause" else (mode or "").upper()
            if wanted not in MODES:
                raise LinkError(f"mode {mode!r}: expected AUTO or HOLD")
            cmd, params = mav.MAV_CMD_DO_SET_MODE, [1.0, float(MODES[wanted])]
        elif name == "start":
            cmd, params = mav.MAV_CMD_MISSION_START, [0.0, 0.0]
        else:
            raise LinkError(f"command {name!r}: expected arm, disarm, mode, start or pause")
        said = f"{name}{' ' + mode if mode else ''}"
        self.add_event("command", f"{said} sent")
        what: dict[str, Any] = {"command": name, "mode": mode, "mav_cmd": int(cmd)}
        what["params"] = params

        def run(port: _SessionPort, vehicle: Vehicle) -> str:
            # logged here, in the session's thread: the only one that writes the run log
            self._note("command", f"{said} sent", **what)
            args = [*params, *[0.0] * (7 - len(params))]
            port.send(
                mav.MAVLink_command_long_message(vehicle.system, vehicle.component, cmd, 0, *args)
            )
            deadline = time.monotonic() + COMMAND_TIMEOUT_S
            while (left := deadline - time.monotonic()) > 0:
                msg = port.recv(left)
                if msg is not None and msg.get_type() == "COMMAND_ACK" and msg.command == cmd:
                    result = mav.enums["MAV_RESULT"].get(msg.result)
                    text = result.name if result else str(msg.result)
                    self.add_event("command_ack", f"{name}: {text}", result=text)
                    level = INFO if msg.result == mav.MAV_RESULT_ACCEPTED else WARNING
                    self._note("command_ack", f"{said}: {text}", level, command=name, result=text)
                    return str(text)
            self.add_event("command_ack", f"{name}: no answer")
            self._note("command_ack", f"{said}: no answer", WARNING, command=name, result=None)
            raise LinkError(f"{name}: the vehicle did not answer in {COMMAND_TIMEOUT_S:g} s")

        return self.submit(run)

    def _note(self, kind: EventKind, message: str, level: int = INFO, **data: Any) -> None:
        """Write an event to the session's run log, when it has one."""
        if self.log is not None:
            self.log.note(kind, message, level, **data)

    def view(self) -> dict[str, Any]:
        """Return status, vehicle and telemetry as JSON-ready data.

        ``telemetry.waypoint_index``: the primary-route waypoint the vehicle is driving to,
        from MISSION_CURRENT, once this link has uploaded or downloaded the mission.
        """
        telemetry = self.telemetry.view()
        seq = telemetry.get("mission_seq")
        telemetry["waypoint_index"] = self.waypoint_of_seq.get(seq) if seq is not None else None
        return {
            "endpoint": self.endpoint,
            "status": self.status,
            "reconnecting": self.status == "lost",  # it keeps listening and sending heartbeats
            "vehicle": self.vehicle.as_dict() if self.vehicle else None,
            "telemetry": telemetry,
        }

    def close(self, summary: dict[str, Any] | None = None) -> None:
        """Stop the thread, close the connection and end the log."""
        self.stop.set()
        if self.thread.is_alive() and threading.current_thread() is not self.thread:
            self.thread.join(timeout=5)
        if self.log is not None:
            self.log.end(summary or {"status": "completed", "reason": "link closed"})
