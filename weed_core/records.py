"""What the simulator streams while it runs, and the interface that receives it.

The simulator calls a :class:`Recorder` as it goes (``begin`` once, then samples in time order,
``end`` once), so a log writer can put each sample on disk as it arrives and a crash leaves a
readable file. Times are seconds since mission start; positions are local ENU metres at the
mission origin; yaw is radians CCW from east (x). Sample classes are slotted; the four the
simulator makes tens of times a simulated second (state, GPS, compass, sonar) are not frozen,
because a frozen dataclass's ``__init__`` sets each field through ``object.__setattr__`` and
costs three to four times as much: treat every sample as read-only all the same. Those four
also write their own ``__init__`` (``init=False``): the one ``dataclasses`` generates is made
at import time, so it stays interpreted in the compiled build (about 250 ns for three fields
against 37 ns compiled; 1 us for a state sample, 66,000 of them in the finale).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal, Protocol

EventKind = Literal[
    "mission_start",
    "leg_start",
    "waypoint_reached",
    "scan_start",
    "scan_frame",
    "scan_end",
    "target_identified",
    "target_detected",
    "sonar_slow",
    "sonar_clear",
    "avoidance_start",
    "avoidance_end",
    "progress_timeout",
    "route_switch",
    "derate",
    "shutdown",
    "contact",
    "disabled",
    "geofence_breach",
    "budget_exceeded",
    "mission_end",
    # a vehicle link's session (weed_core.link): the vehicle's STATUSTEXT, our commands and
    # the vehicle's answers to them
    "statustext",
    "command",
    "command_ack",
]

# foxglove.Log levels
DEBUG, INFO, WARNING, ERROR, FATAL = 1, 2, 3, 4, 5


@dataclass(frozen=True, slots=True)
class RunHeader:
    """Everything a log needs to be replayed alone: the mission travels inside the log."""

    mission: dict[str, Any]  # native mission JSON (Mission.model_dump(mode="json"))
    robot_config: dict[str, Any]  # RobotConfig.model_dump(mode="json")
    seed: int
    origin_lat: float
    origin_lon: float
    source: str = "weed-simulator"  # or e.g. "robot" for imported logs
    mission_geojson: dict[str, Any] | None = None  # for Foxglove's map panel
    extra: dict[str, Any] = field(default_factory=dict)


@dataclass(slots=True, init=False)
class StateSample:
    """Robot state at one instant: truth, estimate, modules, wheels and drivers."""

    t_s: float
    x_m: float
    y_m: float
    yaw_rad: float
    est_x_m: float
    est_y_m: float
    est_yaw_rad: float
    vx_mps: float  # body frame, +x forward
    vy_mps: float  # body frame, +y left
    w_radps: float  # CCW
    module_angles_rad: tuple[float, float, float]  # relative to the body, within +-90 deg
    module_target_angles_rad: tuple[float, float, float]
    wheel_speeds_mps: tuple[float, float, float, float, float, float]  # paper numbering v1..v6
    driver_temps_c: tuple[float, float, float, float, float, float]
    derate_factor: float  # 1.0 = full power
    speed_scale_k: float  # the paper's k from sonar (1.0 = no obstacle)
    slip_mps: float  # forward-kinematics residual
    route_index: int  # index into mission.routes (0 = primary)
    mode: str  # executive state: "leg", "pause", "scan", "avoid", "done", ...

    def __init__(
        self,
        t_s: float,
        x_m: float,
        y_m: float,
        yaw_rad: float,
        est_x_m: float,
        est_y_m: float,
        est_yaw_rad: float,
        vx_mps: float,
        vy_mps: float,
        w_radps: float,
        module_angles_rad: tuple[float, float, float],
        module_target_angles_rad: tuple[float, float, float],
        wheel_speeds_mps: tuple[float, float, float, float, float, float],
        driver_temps_c: tuple[float, float, float, float, float, float],
        derate_factor: float,
        speed_scale_k: float,
        slip_mps: float,
        route_index: int,
        mode: str,
    ) -> None:
        self.t_s = t_s
        self.x_m = x_m
        self.y_m = y_m
        self.yaw_rad = yaw_rad
        self.est_x_m = est_x_m
        self.est_y_m = est_y_m
        self.est_yaw_rad = est_yaw_rad
        self.vx_mps = vx_mps
        self.vy_mps = vy_mps
        self.w_radps = w_radps
        self.module_angles_rad = module_angles_rad
        self.module_target_angles_rad = module_target_angles_rad
        self.wheel_speeds_mps = wheel_speeds_mps
        self.driver_temps_c = driver_temps_c
        self.derate_factor = derate_factor
        self.speed_scale_k = speed_scale_k
        self.slip_mps = slip_mps
        self.route_index = route_index
        self.mode = mode


@dataclass(slots=True, init=False)
class GpsFix:
    """One GPS fix as the receiver reports it."""

    t_s: float
    lat: float
    lon: float
    x_m: float
    y_m: float
    sigma_m: float

    def __init__(
        self,
        t_s: float,
        lat: float,
        lon: float,
        x_m: float,
        y_m: float,
        sigma_m: float,
    ) -> None:
        self.t_s = t_s
        self.lat = lat
        self.lon = lon
        self.x_m = x_m
        self.y_m = y_m
        self.sigma_m = sigma_m


@dataclass(slots=True, init=False)
class CompassReading:
    """Compass heading as measured, ENU yaw (rad); the log also writes it as compass degrees."""

    t_s: float
    yaw_rad: float
    gyro_radps: float

    def __init__(
        self,
        t_s: float,
        yaw_rad: float,
        gyro_radps: float,
    ) -> None:
        self.t_s = t_s
        self.yaw_rad = yaw_rad
        self.gyro_radps = gyro_radps


@dataclass(slots=True, init=False)
class SonarReading:
    """One sonar ranging; range None when nothing echoed within max range."""

    t_s: float
    index: int  # 0..5
    bearing_body_rad: float
    range_m: float | None

    def __init__(
        self,
        t_s: float,
        index: int,
        bearing_body_rad: float,
        range_m: float | None,
    ) -> None:
        self.t_s = t_s
        self.index = index
        self.bearing_body_rad = bearing_body_rad
        self.range_m = range_m


@dataclass(frozen=True, slots=True)
class CameraFrame:
    """A camera frame with its pose (taken during scans, and by the moving camera)."""

    t_s: float
    x_m: float
    y_m: float
    yaw_rad: float
    hfov_rad: float
    range_m: float
    scan_id: str | None  # "<route id>:<waypoint index>" during a scan, else None
    targets_in_view: tuple[str, ...]  # target ids identified in this frame


@dataclass(frozen=True, slots=True)
class Event:
    """Something that happened; written as foxglove.Log with the data as JSON."""

    t_s: float
    kind: EventKind
    message: str
    level: int = INFO
    data: dict[str, Any] = field(default_factory=dict)


class Recorder(Protocol):
    """Receives a run as it happens. Implementations: MCAP writer, in-memory, progress relay."""

    def begin(self, header: RunHeader) -> None:
        """Start a run."""

    def state(self, s: StateSample) -> None:
        """Record the robot state (the simulator decimates to its log rate)."""

    def gps(self, f: GpsFix) -> None:
        """Record a GPS fix."""

    def compass(self, c: CompassReading) -> None:
        """Record a compass reading."""

    def sonar(self, r: SonarReading) -> None:
        """Record one sonar ranging."""

    def camera(self, f: CameraFrame) -> None:
        """Record a camera frame pose."""

    def event(self, e: Event) -> None:
        """Record an event."""

    def end(self, summary: dict[str, Any]) -> None:
        """Finish the run with its summary (the JSON of ``weed simulate --json``)."""


class NullRecorder:
    """A recorder that keeps nothing (for runs that only want the summary)."""

    def begin(self, header: RunHeader) -> None:
        """Ignore."""

    def state(self, s: StateSample) -> None:
        """Ignore."""

    def gps(self, f: GpsFix) -> None:
        """Ignore."""

    def compass(self, c: CompassReading) -> None:
        """Ignore."""

    def sonar(self, r: SonarReading) -> None:
        """Ignore."""

    def camera(self, f: CameraFrame) -> None:
        """Ignore."""

    def event(self, e: Event) -> None:
        """Ignore."""

    def end(self, summary: dict[str, Any]) -> None:
        """Ignore."""


class MemoryRecorder:
    """A recorder that keeps everything in lists (tests, small runs)."""

    def __init__(self) -> None:
        self.header: RunHeader | None = None
        self.states: list[StateSample] = []
        self.fixes: list[GpsFix] = []
        self.compasses: list[CompassReading] = []
        self.sonars: list[SonarReading] = []
        self.frames: list[CameraFrame] = []
        self.events: list[Event] = []
        self.summary: dict[str, Any] | None = None

    def begin(self, header: RunHeader) -> None:
        """Keep the header."""
        self.header = header

    def state(self, s: StateSample) -> None:
        """Keep the sample."""
        self.states.append(s)

    def gps(self, f: GpsFix) -> None:
        """Keep the fix."""
        self.fixes.append(f)

    def compass(self, c: CompassReading) -> None:
        """Keep the reading."""
        self.compasses.append(c)

    def sonar(self, r: SonarReading) -> None:
        """Keep the ranging."""
        self.sonars.append(r)

    def camera(self, f: CameraFrame) -> None:
        """Keep the frame."""
        self.frames.append(f)

    def event(self, e: Event) -> None:
        """Keep the event."""
        self.events.append(e)

    def end(self, summary: dict[str, Any]) -> None:
        """Keep the summary."""
        self.summary = summary
