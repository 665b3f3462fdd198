"""The closed loop of one run, stepped at the control rate.

Per step: odometry and gyro predict the filter; GPS, compass and the next sonar fire when due;
the executive turns the estimate into a body twist; the robot core steps its controller and
plant; the body stops at obstacles; the drivers heat; then the world checks hazards and the
geofence. Each is a method of :class:`Loop` (compiled with mypyc, a call between them costs
nanoseconds); the arithmetic is plain floats (numpy only where many edges meet).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, Final

from weed_core.estimation.ekf import PoseFilter, TruthEstimator
from weed_core.mission.model import Mission
from weed_core.nav.executive import Command, Executive
from weed_core.robot.config import RobotConfig
from weed_core.robot.drive import Robot
from weed_core.robot.kinematics import Float3
from weed_core.sensors import Camera, Compass, Gps, Gyro, Noise, Odometry, SonarRing
from weed_core.sim.recorder import (
    ERROR,
    FATAL,
    INFO,
    WARNING,
    CompassReading,
    Event,
    EventKind,
    GpsFix,
    Recorder,
    SonarReading,
    StateSample,
)
from weed_core.sim.sightings import Sightings
from weed_core.sim.state import state_sample
from weed_core.world.geoapprox import GeoApprox
from weed_core.world.model import GeofenceWatch, WorldModel
from weed_core.world.raycast import EdgeCache, slide

# Final: compiled, constants (a plain module name is a dict lookup at each use).
STATE_RATE_HZ: Final = 10.0  # state samples to the recorder
# The drivers' heat (each motor's I^2 dt) is loaded every control step; their temperatures and
# derating levels move at 5 Hz (time constant ~20 min: the span's mean power is exact enough).
THERMAL_PERIOD_S: Final = 0.2
MOVING_FRAME_PERIOD_S: Final = 1.0  # the camera also looks while the robot moves
GEOFENCE_PERIOD_S: Final = 0.5
CALLBACK_PERIOD_S: Final = 10.0  # progress and cancel, simulated seconds
CLEARANCE_WATCH_M: Final = 6.0  # clearance is measured exactly when this close, m
BODY_RADIUS_MARGIN_M: Final = 0.08  # wheels reach past the pivot triangle's circumcircle, m
_hypot: Final = math.hypot  # no mypyc primitive: a static spares the lookup in math per call


ProgressFn = Callable[[float, float], None]  # (fraction of the route done, sim time s)
CancelFn = Callable[[], bool]  # True: stop the run now


class Loop:
    """State of one run; :meth:`run` steps it to the end, one named stage after another.

    A step: dead reckoning (odometry and gyro predict the filter), the fixes that are due (GPS,
    compass, sonar), the executive's decision, the camera's look, the robot core's act, the
    move (contact with obstacles), the drivers' heat and the world's watch (hazards, geofence);
    then the tick records state, reports progress and polls cancel.
    """

    executive: Executive

    def __init__(
        self,
        mission: Mission,
        cfg: RobotConfig,
        world: WorldModel,
        geo: GeoApprox,
        robot: Robot,
        noise: Noise,
        sonar: SonarRing,
        gps: Gps,
        compass: Compass,
        gyro: Gyro,
        odometry: Odometry,
        camera: Camera,
        estimator: PoseFilter | TruthEstimator,
        cache: EdgeCache,
        recorder: Recorder | None,
    ) -> None:
        self.mission = mission
        self.cfg = cfg
        self.world = world
        self.geo = geo
        self.robot = robot
        self.noise = noise
        self.sonar = sonar
        self.gps = gps
        self.compass = compass
        self.gyro = gyro
        self.odometry = odometry
        self.camera = camera
        self.est = estimator
        self.cache = cache
        self.rec = recorder
        # the recorder's sample methods, looked up once the run has begun (the recorder may
        # set them up in begin): a call through an attribute of a protocol-typed object is a
        # dictionary lookup each time, and they are called tens of times a simulated second
        self._on_state: Callable[[StateSample], object] | None = None
        self._on_gps: Callable[[GpsFix], object] | None = None
        self._on_compass: Callable[[CompassReading], object] | None = None
        self._on_sonar: Callable[[SonarReading], object] | None = None
        self.t = 0.0
        self.steps = 0
        self.event_count = 0
        self.distance_m = 0.0
        self.min_clearance_m = math.inf
        self.peak_temp_c = cfg.thermal.ambient_c
        self.derated_s = 0.0
        self.blocked_s = 0.0
        self.contacts = 0
        self._touching = False
        self.sightings = Sightings(mission, camera, recorder, self.emit)
        self.status = "running"
        self.reason = ""
        self.body_radius_m = cfg.pivot_radius_m + BODY_RADIUS_MARGIN_M
        self._progress_f = 0.0
        # Set-up of the stages: rates as step counts, what this world and robot have.
        self.truth = estimator if isinstance(estimator, TruthEstimator) else None
        dt = self.dt = cfg.dt_s
        self.budget_s = mission.settings.time_budget_s
        self.state_every = max(1, round(cfg.control_rate_hz / STATE_RATE_HZ))
        self.cb_every = max(1, round(CALLBACK_PERIOD_S / dt))
        self.fence_every = max(1, round(GEOFENCE_PERIOD_S / dt))
        self.frame_every = max(1, round(MOVING_FRAME_PERIOD_S / dt))
        self.thermal_every = max(1, round(THERMAL_PERIOD_S / dt))
        self.has_hazards = bool(world.hazards)
        self.has_sonar = cfg.sonar.count > 0
        self.refresh2 = cache.refresh_m * cache.refresh_m
        self.watch_m = CLEARANCE_WATCH_M + self.body_radius_m
        self.fence = GeofenceWatch(world)
        self.inside_fence = True
        # The stages' shared state: the true pose after contact, the drivers' power factor
        # and the gyro rate of this step (the compass record carries it).
        plant = self.plant = robot.plant  # typed, native: read directly by compiled stages
        self.thermal = robot.thermal
        self.x, self.y, self.yaw = plant.x_m, plant.y_m, plant.yaw_rad
        self.derate = robot.thermal.derate_factor
        self._gyro_w = 0.0
        self._pots: Float3 = plant.module_angles_rad  # this step's potentiometer readings

    def emit(self, kind: EventKind, message: str, level: int, data: dict[str, Any]) -> None:
        """Record an event at the current time."""
        self.event_count += 1
        if self.rec is not None:
            self.rec.event(Event(round(self.t, 6), kind, message, level, data))

    def _finish(self, status: str, reason: str, kind: EventKind, msg: str, level: int) -> None:
        self.status, self.reason = status, reason
        self.emit(kind, msg, level, {"reason": reason})

    def run(self, progress: ProgressFn | None, cancel: CancelFn | None) -> None:
        """Step until the mission completes or fails."""
        self._begin()
        while True:
            self.t = self.steps * self.dt
            self._dead_reckon()
            self._fixes()
            cmd = self._decide()
            self._look(cmd)
            if self._ended_before_acting():
                self._state(self.x, self.y, self.yaw, cmd.k, cmd.mode)
                break
            self._act(cmd)
            self._move()
            self._heat()
            self._watch()
            self.steps += 1
            if self._tick(cmd, progress, cancel):
                break
        self._end(progress)

    def _begin(self) -> None:
        """Centre the edge cache on the start and start the executive's first leg."""
        rec = self.rec
        if rec is not None:
            self._on_state, self._on_gps = rec.state, rec.gps
            self._on_compass, self._on_sonar = rec.compass, rec.sonar
        self.cache.update(self.x, self.y)
        self.emit("mission_start", f"mission {self.mission.name}", INFO, {})
        est = self.est
        self.executive.start(est.x, est.y, est.yaw)

    def _dead_reckon(self) -> None:
        """Predict the filter from odometry and gyro; keep the potentiometer readings.

        With perfect sensing nothing is measured (the controller reads the true angles).
        """
        plant = self.plant
        gyro_w = plant.w_radps
        self._gyro_w = gyro_w
        if self.truth is not None:
            return
        odo = self.odometry
        pots = odo.pots(plant.module_angles_rad)
        self._pots = pots
        ovx, ovy, ow = odo.twist(plant.wheel_speeds_mps, pots)
        gyro_w = self.gyro.measure(gyro_w)
        self._gyro_w = gyro_w
        self.est.predict(ovx, ovy, ow, gyro_w, self.dt)

    def _fixes(self) -> None:
        """Take the GPS fix, compass reading and sonar rangings that are due, into the filter."""
        t = self.t
        gps, compass, sonar = self.gps, self.compass, self.sonar
        if t + 1e-9 >= gps.next_t_s:
            gx, gy = gps.measure(t, self.x, self.y)
            self.est.update_gps(gx, gy)
            on_gps = self._on_gps
            if on_gps is not None:
                lat, lon = self.geo.to_geodetic(gx, gy)
                on_gps(GpsFix(t, lat, lon, gx, gy, gps.sigma_m))
        if t + 1e-9 >= compass.next_t_s:
            cy = compass.measure(self.yaw)
            self.est.update_compass(cy)
            on_compass = self._on_compass
            if on_compass is not None:
                on_compass(CompassReading(t, cy, self._gyro_w))
        while self.has_sonar and t + 1e-9 >= sonar.next_t_s:
            idx, bearing, rng = sonar.fire(self.cache, self.x, self.y, self.yaw)
            on_sonar = self._on_sonar
            if on_sonar is not None:
                on_sonar(SonarReading(t, idx, bearing, rng))

    def _decide(self) -> Command:
        """Return the executive's command for this step, from the estimate and the sonar."""
        est, sonar = self.est, self.sonar
        return self.executive.step(
            self.t, est.x, est.y, est.yaw, sonar.last_m, self.derate, self.dt, sonar.version
        )

    def _look(self, cmd: Command) -> None:
        """Take a camera frame when a scan asks for one, and once a second while driving."""
        if cmd.frame_scan_id is not None:
            self.sightings.look(self.t, self.x, self.y, self.yaw, cmd.frame_scan_id)
        elif self.steps % self.frame_every == 0 and cmd.mode in ("leg", "avoid"):
            self.sightings.look(self.t, self.x, self.y, self.yaw, None)

    def _ended_before_acting(self) -> bool:
        """Take the executive's outcome, or fail on the time budget; return True when over."""
        out = self.executive.out
        if out.status != "running":
            self.status, self.reason = out.status, out.reason
        elif self.t >= self.budget_s:
            self._finish("failed", "budget", "budget_exceeded", "time budget spent", ERROR)
        return self.status != "running"

    def _act(self, cmd: Command) -> None:
        """Step the robot core (controller and plant; the loop heats the drivers itself).

        ``self.robot`` is the concrete ``Robot``, not the ``DriveLike`` protocol: compiled,
        the call is then a direct C call instead of a Python method call with boxed floats.
        ``Robot.act`` is its ``step`` without building the twist it returns.
        """
        pots = self._pots if self.truth is None else self.plant.module_angles_rad
        self.robot.act(cmd.vx_mps, cmd.vy_mps, cmd.w_radps, self.dt, 1.0, pots)

    def _move(self) -> None:
        """Take the plant's new pose, stopped at obstacles; track clearance and distance.

        The exact clearance is measured only when the cache's lower bound says an obstacle is
        within the watch distance, and then every step when touching is possible, else at the
        state rate.
        """
        plant, cache, body_r = self.plant, self.cache, self.body_radius_m
        x, y = self.x, self.y
        nx, ny = plant.x_m, plant.y_m
        ddx, ddy = nx - cache.cx, ny - cache.cy
        moved2 = ddx * ddx + ddy * ddy
        if moved2 > self.refresh2:
            cache.update(nx, ny)
            moved2 = 0.0
        bound = cache.nearest_m - math.sqrt(moved2)  # lower bound on the clearance
        touching = False
        if bound < self.watch_m and (bound < body_r + 0.1 or self.steps % self.state_every == 0):
            d = cache.distance(nx, ny)
            if d < body_r:  # the robot cannot enter an obstacle: it slides along it
                nx, ny, d = slide(cache, body_r, x, y, nx, ny)
                plant.x_m, plant.y_m = nx, ny
                self.blocked_s += self.dt
                touching = True
            self.min_clearance_m = min(self.min_clearance_m, d - body_r)
        if touching != self._touching:
            self._touching = touching
            if touching:
                self.contacts += 1
                pos = {"x_m": round(nx, 2), "y_m": round(ny, 2)}
                self.emit("contact", "touched an obstacle", WARNING, pos)
        self.distance_m += _hypot(nx - x, ny - y)
        self.x, self.y, self.yaw = nx, ny, plant.yaw_rad
        truth = self.truth
        if truth is not None:
            truth.set_truth(nx, ny, self.yaw, plant.vx_mps, plant.vy_mps, plant.w_radps)

    def _heat(self) -> None:
        """Load the drivers with this step's currents; move their temperatures at 5 Hz."""
        thermal = self.thermal
        thermal.load(self.plant.wheel_speeds_mps, self.dt)
        if self.steps % self.thermal_every == 0:
            derate = thermal.advance()
            if derate != self.derate:
                self._derate_event(derate, self.derate)
                self.derate = derate
            if thermal.shutdown:
                self._finish("failed", "overheated", "shutdown", "motor drivers shut down", FATAL)
        if self.derate < 1.0:
            self.derated_s += self.dt

    def _watch(self) -> None:
        """Fail on entering a hazard; log leaving the geofence (checked twice a second)."""
        x, y = self.x, self.y
        if self.has_hazards:
            hz = self.world.hazard_at(x, y)
            if hz is not None and self.status == "running":
                self._finish("failed", "disabled", "disabled", f"entered {hz[1]} {hz[0]}", FATAL)
        if self.steps % self.fence_every == 0:
            inside = self.fence.inside(x, y)
            if inside != self.inside_fence:
                self.inside_fence = inside
                if not inside:
                    pos = {"x_m": round(x, 2), "y_m": round(y, 2)}
                    self.emit("geofence_breach", "left the geofence", ERROR, pos)

    def _tick(self, cmd: Command, progress: ProgressFn | None, cancel: CancelFn | None) -> bool:
        """Record state, report progress and poll cancel after a step; return True when over."""
        i = self.steps
        if i % self.state_every == 0:
            self._state(self.x, self.y, self.yaw, cmd.k, cmd.mode)
        if i % self.cb_every == 0:
            if progress is not None:
                progress(self._fraction(), i * self.dt)
            if cancel is not None and cancel():
                self.t = i * self.dt
                self._finish("failed", "cancelled", "mission_end", "cancelled", WARNING)
        if self.status != "running":
            self.t = i * self.dt
            self._state(self.x, self.y, self.yaw, cmd.k, "done")
            return True
        return False

    def _end(self, progress: ProgressFn | None) -> None:
        """Record the end of the mission and report the final progress."""
        self.t = self.steps * self.dt
        if self.reason != "cancelled":  # a cancel already recorded its mission_end
            msg = f"mission {self.status}: {self.reason}"
            self.emit("mission_end", msg, INFO if self.status == "completed" else ERROR, {})
        if progress is not None:
            # A run that stopped short reports how far it got, not 100 %.
            progress(1.0 if self.status == "completed" else self._fraction(), self.t)

    def _derate_event(self, factor: float, before: float) -> None:
        temps = self.thermal.temps_c
        self.emit(
            "derate",
            f"drivers derated to {factor:.0%}" if factor < before else f"power {factor:.0%}",
            WARNING,
            {"factor": factor, "before": before, "max_temp_c": round(max(temps), 2)},
        )

    def _fraction(self) -> float:
        """Share of the current route done (waypoints plus the running leg), never falling."""
        ex = self.executive
        n = len(ex.route.waypoints)
        leg = ex.leg
        part = 0.0
        if leg is not None and leg.profile.duration_s > 0 and ex.mode == "leg":
            part = min(1.0, leg.tau_s / leg.profile.duration_s)
        f = min(1.0, (ex.wp + part) / n) if n else 1.0
        self._progress_f = max(self._progress_f, f)
        return self._progress_f

    def _state(self, x: float, y: float, yaw: float, k: float, mode: str) -> None:
        """Track the drivers' peak temperature; record a state sample when logging."""
        peak = self.thermal.max_temp_c()  # builtin max() is a Python call compiled
        if peak > self.peak_temp_c:
            self.peak_temp_c = peak
        on_state = self._on_state
        if on_state is None:
            return
        pose = (x, y, yaw)
        route = self.executive.route.index
        on_state(state_sample(self.t, pose, self.robot, self.est, k, mode, route))

    def summary(self, wall_s: float) -> dict[str, Any]:
        """Return the JSON summary of the run."""
        out = self.executive.out
        clear = self.min_clearance_m
        return {
            "status": self.status,
            "reason": self.reason,
            "mission": self.mission.name,
            "sim_time_s": round(self.t, 3),
            "wall_time_s": round(wall_s, 3),
            "real_time_factor": round(self.t / wall_s, 1) if wall_s > 0 else None,
            "distance_m": round(self.distance_m, 3),
            "waypoints_reached": dict(out.waypoints_reached),
            "route_switches": list(out.route_switches),
            "final_route": self.executive.route.id,
            "targets_identified": self.sightings.identified_in_order(),
            "avoidances": out.avoidances,
            "min_clearance_m": None if math.isinf(clear) else round(clear, 3),
            "peak_driver_temp_c": round(self.peak_temp_c, 2),
            "derated_time_s": round(self.derated_s, 3),
            "blocked_time_s": round(self.blocked_s, 3),
            "contacts": self.contacts,
        }
