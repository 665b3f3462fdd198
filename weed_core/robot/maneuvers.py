"""The paper's section 5 maneuvers, run through the full closed loop.

Each preset gives, as a function of time, a world-frame velocity of the centroid (ENU, m/s) and
a body yaw rate (rad/s, CCW). Every control step the runner rotates the world velocity into the
body frame with the body's yaw (predicted to mid-step, where the plant integrates), hands the
twist to the :class:`~weed_core.robot.drive.DriveController`, and steps the
:class:`~weed_core.robot.plant.RobotPlant` with the six wheel commands; nothing writes the
expected path. A proportional correction (``track_gain_per_s``) pulls the pose back onto the
preset's reference trajectory, as the robot would with its wheel odometry (in simulation the
odometry equals the plant's pose); without it, the slip during each module flip (a 180 deg sweep
on the spot while the body keeps moving) leaves the robot some centimetres off per flip.

The paper draws Z down, so its rotations are clockwise-positive: its clockwise spin of 5.1 is a
negative ENU yaw rate here, and its 0.5235 rad/s of 5.2 is likewise taken as clockwise. The
paper's x and y axes are kept as drawn (x east, y north).

* ``linear-spin`` (5.1, Fig. 11): 1 m/s along +y while the body turns -360 deg in 5 s.
* ``curvilinear-spin`` (5.2, Fig. 12): x at 0.1 m/s, y rate rising linearly 0 -> 0.1 m/s over
  the run, body at -0.5235 rad/s (one turn in 12 s).
* ``panning`` (5.3, Fig. 13-14): 0.5 m/s along an arc of radius 5 m; the body pans +-45 deg about
  the direction of travel with a 4 s period, so its rate is the path's 0.1 rad/s plus a sinusoid.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from weed_core.records import INFO, Event, Recorder, RunHeader, StateSample
from weed_core.robot.config import RobotConfig
from weed_core.robot.drive import Robot
from weed_core.robot.kinematics import body_from_world
from weed_core.site import DEFAULT_ORIGIN_LAT, DEFAULT_ORIGIN_LON

F64 = npt.NDArray[np.float64]

ORIGIN_LAT, ORIGIN_LON = DEFAULT_ORIGIN_LAT, DEFAULT_ORIGIN_LON  # where maneuver logs are placed


@dataclass(frozen=True)
class ManeuverSpec:
    """A preset: what it commands, for how long by default, and where the body starts."""

    name: str
    description: str
    default_duration_s: float
    initial_yaw_rad: float
    command: Callable[[float, float], tuple[float, float, float]]  # (t, duration) -> command


def _linear_spin(t: float, duration: float) -> tuple[float, float, float]:
    return 0.0, 1.0, -2.0 * math.pi / 5.0


def _curvilinear_spin(t: float, duration: float) -> tuple[float, float, float]:
    return 0.1, 0.1 * min(1.0, t / duration), -0.5235


_PAN_AMPLITUDE_RAD = math.radians(45.0)
_PAN_PERIOD_S = 4.0
_PAN_SPEED_MPS = 0.5
_PAN_PATH_RATE_RADPS = 0.1  # 0.5 m/s on a 5 m radius


def _panning(t: float, duration: float) -> tuple[float, float, float]:
    course = math.pi / 2 + _PAN_PATH_RATE_RADPS * t
    pan_rate = _PAN_AMPLITUDE_RAD * (2 * math.pi / _PAN_PERIOD_S)
    w = _PAN_PATH_RATE_RADPS + pan_rate * math.cos(2 * math.pi * t / _PAN_PERIOD_S)
    return _PAN_SPEED_MPS * math.cos(course), _PAN_SPEED_MPS * math.sin(course), w


MANEUVERS: dict[str, ManeuverSpec] = {
    "linear-spin": ManeuverSpec(
        "linear-spin",
        "5.1: 1 m/s along +y while the body turns -360 deg (clockwise) in 5 s",
        5.0,
        math.pi / 2,
        _linear_spin,
    ),
    "curvilinear-spin": ManeuverSpec(
        "curvilinear-spin",
        "5.2: x 0.1 m/s, y rate rising 0 -> 0.1 m/s, body -0.5235 rad/s (one turn in 12 s)",
        12.0,
        math.pi / 2,
        _curvilinear_spin,
    ),
    "panning": ManeuverSpec(
        "panning",
        "5.3: 0.5 m/s on a 5 m arc, body panning +-45 deg about the track every 4 s",
        16.0,
        math.pi / 2,
        _panning,
    ),
}


@dataclass(frozen=True)
class ManeuverResult:
    """A maneuver as arrays, one row per control step (N rows, t = 0 first).

    Attributes
    ----------
    t_s, x_m, y_m, heading_rad : (N,) float64
        Centroid pose, ENU metres and yaw CCW from +x.
    module_x_m, module_y_m : (N, 3) float64
        Module pivots in the world.
    module_angles_rad, target_angles_rad : (N, 3) float64
        Measured and commanded module angles relative to the body.
    flipped : (N, 3) bool
        Whether each module drives flipped (target = pivot velocity turned by 180 deg).
    wheel_speeds_mps : (N, 6) float64
        v1..v6, paper numbering (left, right per module).
    slip_mps : (N,) float64
        Forward-kinematics residual of each step.
    ref_x_m, ref_y_m, ref_heading_rad : (N,) float64
        The preset's reference trajectory (its commands integrated).
    """

    name: str
    dt_s: float
    t_s: F64
    x_m: F64
    y_m: F64
    heading_rad: F64
    module_x_m: F64
    module_y_m: F64
    module_angles_rad: F64
    target_angles_rad: F64
    flipped: npt.NDArray[np.bool_]
    wheel_speeds_mps: F64
    slip_mps: F64
    ref_x_m: F64
    ref_y_m: F64
    ref_heading_rad: F64

    @property
    def flip_count(self) -> int:
        """Return how many times any module changed between flipped and not flipped."""
        return int(np.count_nonzero(np.diff(self.flipped.astype(np.int8), axis=0)))

    def summary(self) -> dict[str, Any]:
        """Return the headline numbers (distance, turn, worst slip, flips)."""
        return {
            "maneuver": self.name,
            "duration_s": float(self.t_s[-1]),
            "distance_m": float(np.sum(np.hypot(np.diff(self.x_m), np.diff(self.y_m)))),
            "displacement_m": [
                float(self.x_m[-1] - self.x_m[0]),
                float(self.y_m[-1] - self.y_m[0]),
            ],
            "turn_rad": float(self.heading_rad[-1] - self.heading_rad[0]),
            "max_slip_mps": float(np.max(self.slip_mps)),
            "max_tracking_error_m": float(
                np.max(np.hypot(self.x_m - self.ref_x_m, self.y_m - self.ref_y_m))
            ),
            "module_flips": self.flip_count,
        }


def _wrap(a: float) -> float:
    return math.remainder(a, 2.0 * math.pi)


def run_maneuver(
    name: str,
    duration_s: float | None = None,
    config: RobotConfig | None = None,
    recorder: Recorder | None = None,
    track_gain_per_s: float = 5.0,
    record_rate_hz: float = 50.0,
) -> ManeuverResult:
    """Run a section 5 preset through the closed loop; return its arrays.

    With a ``recorder`` the run streams to it: ``begin`` with a :class:`RunHeader` (a small
    mission holding the reference path, placed at Copehill Down), a :class:`StateSample` at
    ``record_rate_hz``, and ``end`` with a summary shaped like ``weed simulate --json``.
    """
    if name not in MANEUVERS:
        raise ValueError(f"unknown maneuver {name!r}; choose one of {', '.join(MANEUVERS)}")
    spec = MANEUVERS[name]
    config = config if config is not None else RobotConfig()
    duration = spec.default_duration_s if duration_s is None else duration_s
    if not duration > 0.0 or math.isinf(duration):
        raise ValueError(f"duration_s must be a positive number of seconds, got {duration_s}")
    dt = config.dt_s
    steps = round(duration / dt)
    wall0 = time.perf_counter()

    def command(t: float) -> tuple[float, float, float]:
        return spec.command(t, duration)

    robot = Robot(config, yaw_rad=spec.initial_yaw_rad)
    vxw, vyw, w0 = command(0.0)
    robot.start_rolling(*body_from_world(vxw, vyw, spec.initial_yaw_rad), w0)
    plant = robot.plant

    rows: dict[str, list[Any]] = {k: [] for k in ("t", "x", "y", "h", "mx", "my", "ma", "ta")}
    rows.update({k: [] for k in ("fl", "v", "slip", "rx", "ry", "rh")})
    ref = [0.0, 0.0, spec.initial_yaw_rad]
    targets = tuple(plant.module_angles_rad)
    flips: tuple[bool, ...] = (False, False, False)
    record_every = max(1, round(1.0 / (record_rate_hz * dt)))

    def keep(t: float, slip: float) -> None:
        mx, my = plant.module_positions_m()
        rows["t"].append(t)
        rows["x"].append(plant.x_m)
        rows["y"].append(plant.y_m)
        rows["h"].append(plant.yaw_rad)
        rows["mx"].append(mx)
        rows["my"].append(my)
        rows["ma"].append(tuple(plant.module_angles_rad))
        rows["ta"].append(targets)
        rows["fl"].append(flips)
        rows["v"].append(tuple(plant.wheel_speeds_mps))
        rows["slip"].append(slip)
        rows["rx"].append(ref[0])
        rows["ry"].append(ref[1])
        rows["rh"].append(ref[2])

    if recorder is not None:
        recorder.begin(_header(name, spec, config, duration))
        recorder.event(Event(0.0, "mission_start", f"maneuver {name}: {spec.description}"))
        recorder.state(_sample(robot, 0.0, 0.0))
    keep(0.0, 0.0)
    for k in range(steps):
        t = k * dt
        vxw, vyw, w = command(t)
        # Proportional correction towards the reference pose (odometry = truth here).
        vxw += track_gain_per_s * (ref[0] - plant.x_m)
        vyw += track_gain_per_s * (ref[1] - plant.y_m)
        w += track_gain_per_s * _wrap(ref[2] - plant.yaw_rad)
        # The plant moves with the mid-step heading: rotate by that, not the current one.
        vx, vy = body_from_world(vxw, vyw, plant.yaw_rad + 0.5 * w * dt)
        twist = robot.step(vx, vy, w, dt)
        out = robot.last_output
        assert out is not None
        targets, flips = out.target_angles_rad, out.flipped
        # Advance the reference with the preset's own commands (midpoint rule).
        rvx, rvy, rw = command(t + 0.5 * dt)
        ref[0] += rvx * dt
        ref[1] += rvy * dt
        ref[2] += rw * dt
        keep(t + dt, twist.slip_mps)
        if recorder is not None and (k + 1) % record_every == 0:
            recorder.state(_sample(robot, t + dt, twist.slip_mps))

    result = ManeuverResult(
        name=name,
        dt_s=dt,
        t_s=np.asarray(rows["t"], dtype=np.float64),
        x_m=np.asarray(rows["x"], dtype=np.float64),
        y_m=np.asarray(rows["y"], dtype=np.float64),
        heading_rad=np.asarray(rows["h"], dtype=np.float64),
        module_x_m=np.asarray(rows["mx"], dtype=np.float64),
        module_y_m=np.asarray(rows["my"], dtype=np.float64),
        module_angles_rad=np.asarray(rows["ma"], dtype=np.float64),
        target_angles_rad=np.asarray(rows["ta"], dtype=np.float64),
        flipped=np.asarray(rows["fl"], dtype=np.bool_),
        wheel_speeds_mps=np.asarray(rows["v"], dtype=np.float64),
        slip_mps=np.asarray(rows["slip"], dtype=np.float64),
        ref_x_m=np.asarray(rows["rx"], dtype=np.float64),
        ref_y_m=np.asarray(rows["ry"], dtype=np.float64),
        ref_heading_rad=np.asarray(rows["rh"], dtype=np.float64),
    )
    if recorder is not None:
        summary = result.summary()
        end_t = float(result.t_s[-1])
        recorder.event(Event(end_t, "mission_end", f"maneuver {name} done", INFO, summary))
        recorder.end(
            {
                "status": "completed",
                "reason": "maneuver",
                "sim_time_s": end_t,
                "wall_time_s": time.perf_counter() - wall0,
                "distance_m": summary["distance_m"],
                "waypoints_reached": 0,
                "route_switches": [],
                "targets_identified": [],
                **summary,
            }
        )
    return result


def _sample(robot: Robot, t: float, slip: float) -> StateSample:
    p, out, th = robot.plant, robot.last_output, robot.thermal
    a, v, temps = p.module_angles_rad, p.wheel_speeds_mps, th.temps_c
    targets = out.target_angles_rad if out is not None else (a[0], a[1], a[2])
    return StateSample(
        t_s=t,
        x_m=p.x_m,
        y_m=p.y_m,
        yaw_rad=p.yaw_rad,
        est_x_m=p.x_m,
        est_y_m=p.y_m,
        est_yaw_rad=p.yaw_rad,
        vx_mps=p.twist.vx_mps,
        vy_mps=p.twist.vy_mps,
        w_radps=p.twist.w_radps,
        module_angles_rad=(a[0], a[1], a[2]),
        module_target_angles_rad=targets,
        wheel_speeds_mps=(v[0], v[1], v[2], v[3], v[4], v[5]),
        driver_temps_c=(temps[0], temps[1], temps[2], temps[3], temps[4], temps[5]),
        derate_factor=th.derate_factor,
        speed_scale_k=1.0,
        slip_mps=slip,
        route_index=0,
        mode="maneuver",
    )


def reference_path(name: str, duration_s: float, dt_s: float = 0.02) -> tuple[F64, F64, F64]:
    """Return the preset's commands integrated (x, y, yaw arrays), starting at the origin."""
    spec = MANEUVERS[name]
    n = round(duration_s / dt_s)
    x, y, h = [0.0], [0.0], [spec.initial_yaw_rad]
    for k in range(n):
        vx, vy, w = spec.command((k + 0.5) * dt_s, duration_s)
        x.append(x[-1] + vx * dt_s)
        y.append(y[-1] + vy * dt_s)
        h.append(h[-1] + w * dt_s)
    return np.asarray(x), np.asarray(y), np.asarray(h)


def _header(name: str, spec: ManeuverSpec, config: RobotConfig, duration: float) -> RunHeader:
    from weed_core.geo import LocalFrame
    from weed_core.mission.model import Mission

    frame = LocalFrame(ORIGIN_LAT, ORIGIN_LON)
    xs, ys, _ = reference_path(name, duration, 0.5)
    waypoints = []
    for x, y in zip(xs, ys, strict=True):
        lat, lon = frame.to_geodetic(float(x), float(y))
        waypoints.append({"lat": lat, "lon": lon})
    mission = Mission.model_validate(
        {
            "name": f"maneuver {name}",
            "description": spec.description,
            "origin": {"lat": ORIGIN_LAT, "lon": ORIGIN_LON},
            "routes": [{"id": "reference", "name": "reference path", "waypoints": waypoints}],
        }
    )
    return RunHeader(
        mission=mission.model_dump(mode="json"),
        robot_config=config.model_dump(mode="json"),
        seed=0,
        origin_lat=ORIGIN_LAT,
        origin_lon=ORIGIN_LON,
        source="weed-maneuver",
        extra={"maneuver": name, "duration_s": duration, "description": spec.description},
    )
