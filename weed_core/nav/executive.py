"""The mission executive: legs, pauses, scans, sonar slow-down and avoidance, route switching.

One :meth:`Executive.step` per control period turns the pose estimate and the latest sonar
ranges into a body twist command. What happens along the way is reported as events through
the ``emit`` callback, never raised: a run always ends with a status and a reason.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Final

from weed_core.geo import LocalFrame, wrap_pi
from weed_core.mission.model import Mission, compass_deg_to_enu_rad
from weed_core.nav.leg import Leg
from weed_core.nav.progress import DisplacementProgressChecker, make_checker
from weed_core.nav.routes import LocalRoute, rejoin_index
from weed_core.records import INFO, WARNING, EventKind
from weed_core.robot.config import RobotConfig
from weed_core.sensors.noise import Noise

# Final: compiled, constants or C statics (a plain module name is a dict lookup at each use).
K_MIN: Final = 0.2  # the sonar speed scale never falls below this while a leg runs
AVOID_SPEED_MPS: Final = 0.5  # avoidance moves are slow: they happen next to something
SCAN_ALIGN_TOL_RAD: Final = math.radians(2.0)
FRONT_HALF_ANGLE_RAD: Final = math.radians(80.0)  # sonars this far off the leg's track count
# ... and keep counting until 10 deg further off: the body's heading wanders by a few degrees,
# and a side obstacle must not flip the speed scale with it.
FRONT_RELEASE_ANGLE_RAD: Final = math.radians(90.0)
# Slowed below slow_range_m, released only from this much further (the state and its events);
# k itself is continuous in the range, 1 at slow_range_m, so it cannot jump at either edge.
SLOW_RELEASE_M: Final = 0.5
K_TRAVEL_TOL_RAD: Final = math.radians(3.0)  # k is recomputed when travel or body turn this much
_atan2: Final = math.atan2  # no mypyc primitive: a static spares the lookup in math per call

Emit = Callable[[EventKind, str, int, dict[str, Any]], None]


@dataclass
class Command:
    """What the executive asks of the drive this step (body frame, +x forward, CCW)."""

    vx_mps: float = 0.0
    vy_mps: float = 0.0
    w_radps: float = 0.0
    k: float = 1.0
    mode: str = "leg"
    frame_scan_id: str | None = None  # take a scan frame this step


@dataclass
class Outcome:
    """How the run is going."""

    status: str = "running"  # running | completed | failed
    reason: str = ""
    waypoints_reached: dict[str, int] = field(default_factory=dict)
    route_switches: list[dict[str, Any]] = field(default_factory=list)
    avoidances: int = 0


class Executive:
    """Drive the mission's routes from the estimate, one control step at a time."""

    def __init__(
        self,
        mission: Mission,
        routes: list[LocalRoute],
        config: RobotConfig,
        frame: LocalFrame,
        noise: Noise,
        emit: Emit,
        path_clear: Callable[[float, float, float, float], bool],
        sonar_bearings_rad: list[float],
    ) -> None:
        s = mission.settings
        self.routes = routes
        self.cfg = config
        self._max_w = config.max_body_rate_radps  # read every step
        self.frame = frame
        self.noise = noise
        self.emit = emit
        self.path_clear = path_clear
        self.bearings = sonar_bearings_rad
        self.slow_m = s.sonar.slow_range_m
        self.avoid_m = s.sonar.avoid_range_m
        self.avoid_s = s.sonar.avoid_duration_s
        self.radius_m = s.waypoint_radius_m
        self.frame_step_default = config.camera.frame_step_deg
        self.progress = make_checker(
            "displacement", s.progress.radius_m, s.progress.time_allowance_s
        )
        # Checked every step: compiled, a call through the protocol is a Python method call
        # with boxed floats, a call on the concrete class a C call.
        p = self.progress
        self._displacement = p if isinstance(p, DisplacementProgressChecker) else None
        self.out = Outcome(waypoints_reached={r.id: 0 for r in routes})
        self.route = routes[0]
        self.wp = 0
        self.mode = "leg"
        self.leg: Leg | None = None
        self.until_s = 0.0
        self.avoid_dir = (0.0, 0.0)
        self.slowed = False
        self._front = [False] * len(sonar_bearings_rad)  # sonar counted as facing the travel
        self.travel_rad = 0.0
        # scan state
        self.scan_id: str | None = None
        self.scan_turned = 0.0
        self.scan_next_frame = 0.0
        self.scan_start_yaw: float | None = None
        self.scan_prev_yaw = 0.0
        self._cmd = Command()
        self._k_key: tuple[int, float, float] = (-2, 0.0, 0.0)
        self._k_val: tuple[float, float] = (1.0, math.inf)

    # --- helpers --------------------------------------------------------------------------

    def _start_leg(self, x: float, y: float, yaw: float, t: float) -> None:
        w = self.route.waypoints[self.wp]
        prev = self.route.waypoints[self.wp - 1] if self.wp > 0 else None
        heading = prev.heading if prev else self.route.heading
        speed = prev.speed_mps if prev else self.route.speed_mps
        self.leg = Leg(
            (x, y),
            (w.x_m, w.y_m),
            speed,
            self.cfg.max_body_accel_mps2,
            heading,
            yaw,
            self.frame,
            self.radius_m,
        )
        self.travel_rad = self.leg.track_rad
        self.mode = "leg"
        data = {"route": self.route.id, "index": self.wp, "length_m": round(self.leg.length_m, 2)}
        # Texts number waypoints from 1 as the editor's table does; data keeps the 0-based index.
        self.emit("leg_start", f"leg to {self.route.label} waypoint {self.wp + 1}", 1, data)

    def _near_ahead(self, ranges: list[float | None], yaw: float) -> float:
        """Return the nearest range from the sonars facing the leg's track (inf: none).

        A sonar joins the front sector within 80 deg of the track and leaves it beyond 90 deg
        (hysteresis). The track, not the commanded direction: slowing down shifts the command
        towards the cross-track correction, which would swing a side sonar in and out.
        """
        near = math.inf
        front = self._front
        travel = self.leg.track_rad if self.leg is not None else self.travel_rad
        for i, b in enumerate(self.bearings):
            off = abs(wrap_pi(yaw + b - travel))
            inside = off <= (FRONT_RELEASE_ANGLE_RAD if front[i] else FRONT_HALF_ANGLE_RAD)
            front[i] = inside
            r = ranges[i]
            if inside and r is not None and r < near:
                near = r
        return near

    def _sonar_k(self, ranges: list[float | None], yaw: float) -> tuple[float, float]:
        """Return (k, nearest range ahead); enter or leave the slowed state with hysteresis.

        Slowed from below ``slow_range_m``, released from ``SLOW_RELEASE_M`` further; while
        slowed k = (r - avoid) / (slow - avoid) within [``K_MIN``, 1]. An event marks each
        change of state.
        """
        near = self._near_ahead(ranges, yaw)
        release = self.slow_m + SLOW_RELEASE_M
        if self.slowed and near >= release:
            self.slowed = False
            r = None if math.isinf(near) else round(near, 3)
            self.emit("sonar_clear", "path clear: full speed", 1, {"range_m": r})
        elif not self.slowed and near < self.slow_m:
            self.slowed = True
            self.emit("sonar_slow", f"obstacle at {near:.2f} m", 1, {"range_m": near})
        if not self.slowed:
            return 1.0, near
        k = (near - self.avoid_m) / (self.slow_m - self.avoid_m)
        return max(K_MIN, min(1.0, k)), near

    def _start_avoid(self, ranges: list[float | None], yaw: float, t: float) -> None:
        rx = ry = 0.0
        for b, r in zip(self.bearings, ranges, strict=True):
            if r is not None and r < self.slow_m:
                wgt = (self.slow_m - r) / self.slow_m
                rx -= wgt * math.cos(yaw + b)
                ry -= wgt * math.sin(yaw + b)
        rep = math.atan2(ry, rx) if (rx or ry) else self.travel_rad + math.pi
        # The random part stays in the half-plane away from the obstacle.
        rnd = rep + (self.noise.uniform() - 0.5) * math.pi
        dx, dy = math.cos(rep) + math.cos(rnd), math.sin(rep) + math.sin(rnd)
        n = math.hypot(dx, dy)
        self.avoid_dir = (dx / n, dy / n)
        self.mode = "avoid"
        self.until_s = t + self.avoid_s
        self.out.avoidances += 1
        self.emit(
            "avoidance_start",
            "obstacle ahead: avoiding",
            WARNING,
            {"direction_rad": round(math.atan2(dy, dx), 4)},
        )

    def _arrive(self, x: float, y: float, yaw: float, t: float) -> None:
        w = self.route.waypoints[self.wp]
        self.out.waypoints_reached[self.route.id] += 1
        self.emit(
            "waypoint_reached",
            f"reached {self.route.label} waypoint {self.wp + 1} {w.name}".rstrip(),
            INFO,
            {"route": self.route.id, "index": self.wp, "name": w.name},
        )
        if w.scan is not None:
            self.mode = "scan"
            self.scan_id = f"{self.route.id}:{self.wp}"
            self.scan_turned = 0.0
            self.scan_next_frame = 0.0
            sc = w.scan
            if sc.sweep_deg >= 360.0:
                self.scan_start_yaw = None
            else:
                centre = compass_deg_to_enu_rad(sc.center_deg) if sc.center_deg is not None else yaw
                self.scan_start_yaw = wrap_pi(centre + math.radians(sc.sweep_deg) / 2.0)
            self.scan_prev_yaw = yaw
            where = f"{self.route.label} waypoint {self.wp + 1}"
            self.emit("scan_start", f"scan at {where}", INFO, {"scan_id": self.scan_id})
            return
        self._after_scan(x, y, yaw, t)

    def _after_scan(self, x: float, y: float, yaw: float, t: float) -> None:
        w = self.route.waypoints[self.wp]
        if w.pause_s > 0.0:
            self.mode = "pause"
            self.until_s = t + w.pause_s
            return
        self._next(x, y, yaw, t)

    def _next(self, x: float, y: float, yaw: float, t: float) -> None:
        self.wp += 1
        self.progress.reset()
        if self.wp >= len(self.route.waypoints):
            self.mode = "done"
            self.out.status = "completed"
            self.out.reason = "completed"
            return
        self._start_leg(x, y, yaw, t)

    def _timeout(self, x: float, y: float, yaw: float, t: float) -> None:
        goal = self.route.waypoints[min(self.wp, len(self.route.waypoints) - 1)]
        self.emit(
            "progress_timeout",
            f"no progress on {self.route.label} towards waypoint {self.wp + 1}",
            WARNING,
            {"route": self.route.id, "index": self.wp},
        )
        nxt = self.route.index + 1
        if nxt >= len(self.routes):
            self.mode = "done"
            self.out.status = "failed"
            self.out.reason = "blocked"
            return
        old = self.route
        self.route = self.routes[nxt]
        self.wp = rejoin_index(self.route, x, y, (goal.x_m, goal.y_m), self.path_clear)
        sw = {"t_s": round(t, 3), "from": old.id, "to": self.route.id, "reason": "progress_timeout"}
        self.out.route_switches.append({**sw, "rejoin_index": self.wp})
        self.emit(
            "route_switch",
            f"switching {old.label} -> {self.route.label}, rejoining at waypoint {self.wp + 1}",
            WARNING,
            {**sw, "rejoin_index": self.wp},
        )
        self.progress.reset()
        self._start_leg(x, y, yaw, t)

    # --- the step -------------------------------------------------------------------------

    def start(self, x: float, y: float, yaw: float) -> None:
        """Begin the first leg of the primary route."""
        self._start_leg(x, y, yaw, 0.0)

    def step(
        self,
        t: float,
        x: float,
        y: float,
        yaw: float,
        ranges: list[float | None],
        derate: float,
        dt: float,
        sonar_version: int = -1,
    ) -> Command:
        """Return the command for this step from the estimate and the latest sonar ranges.

        ``sonar_version`` counts rangings: while it and the travel direction stay the same,
        the sonar speed scale of the previous step still holds (pass -1 to always recompute).
        """
        cmd = self._cmd  # one object reused: the runner reads it before the next step
        cmd.frame_scan_id = None
        mode = self.mode
        if mode == "done":
            cmd.vx_mps = cmd.vy_mps = cmd.w_radps = 0.0
            cmd.mode = mode
            return cmd
        max_w = self._max_w
        wx = wy = w = 0.0
        k = 1.0
        if mode == "leg":
            key = self._k_key
            if (
                sonar_version < 0
                or sonar_version != key[0]
                or abs(self.travel_rad - key[1]) > K_TRAVEL_TOL_RAD
                or abs(yaw - key[2]) > K_TRAVEL_TOL_RAD
            ):
                self._k_val = self._sonar_k(ranges, yaw)
                self._k_key = (sonar_version, self.travel_rad, yaw)
            k, near = self._k_val
            if near < self.avoid_m:
                self._start_avoid(ranges, yaw, t)
                mode = "avoid"
            else:
                assert self.leg is not None
                scale = k if k <= derate else derate  # min() without the call
                wx, wy, w, arrived = self.leg.step(x, y, yaw, scale, dt, max_w)
                if wx or wy:
                    self.travel_rad = _atan2(wy, wx)
                if arrived:
                    self._arrive(x, y, yaw, t)
        if mode == "avoid":
            v = min(AVOID_SPEED_MPS, self.route.speed_mps) * derate
            wx, wy = self.avoid_dir[0] * v, self.avoid_dir[1] * v
            if t >= self.until_s:
                self.emit("avoidance_end", "avoidance over: new leg", INFO, {})
                self._start_leg(x, y, yaw, t)  # the current position becomes the new start
        elif mode == "pause":
            if t >= self.until_s:
                self._next(x, y, yaw, t)
        elif mode == "scan":
            w = self._scan_step(x, y, yaw, t, cmd)
        if self.mode in ("leg", "avoid") and not self._progress_ok(x, y, t):
            self._timeout(x, y, yaw, t)
        c, s = math.cos(yaw), math.sin(yaw)
        cmd.vx_mps, cmd.vy_mps = c * wx + s * wy, -s * wx + c * wy
        cmd.w_radps = w
        cmd.k = k
        cmd.mode = mode
        return cmd

    def _progress_ok(self, x: float, y: float, t: float) -> bool:
        """Return the progress checker's verdict for this step."""
        d = self._displacement
        return d.check(x, y, t) if d is not None else self.progress.check(x, y, t)

    def _scan_step(self, x: float, y: float, yaw: float, t: float, cmd: Command) -> float:
        w = self.route.waypoints[self.wp]
        sc = w.scan
        assert sc is not None
        max_w = self.cfg.max_body_rate_radps
        if self.scan_start_yaw is not None:  # sector: first turn to one end
            err = wrap_pi(self.scan_start_yaw - yaw)
            if abs(err) > SCAN_ALIGN_TOL_RAD:
                self.scan_prev_yaw = yaw
                return max(-max_w, min(max_w, 2.0 * err))
            self.scan_start_yaw = None
            self.scan_prev_yaw = yaw
        self.scan_turned += abs(wrap_pi(yaw - self.scan_prev_yaw))
        self.scan_prev_yaw = yaw
        step = math.radians(sc.frame_step_deg or self.frame_step_default)
        if self.scan_turned + 1e-9 >= self.scan_next_frame:
            cmd.frame_scan_id = self.scan_id
            self.scan_next_frame += step
        if self.scan_turned >= math.radians(sc.sweep_deg):
            self.emit("scan_end", f"scan done at {self.scan_id}", INFO, {"scan_id": self.scan_id})
            self.scan_id = None
            self._after_scan(x, y, yaw, t)
            return 0.0
        return -min(math.radians(sc.rate_deg_s), max_w)  # sweep clockwise, like a compass
