"""The closed loop of one run, stepped at the control rate.

Per step: odometry and gyro predict the filter; GPS, compass and the next sonar fire when due;
the executive turns the estimate into a body twist; the robot core steps its controller, plant
and driver heating; then the world checks collisions, hazards and the geofence. The hot path
keeps attributes in locals and does plain-float arithmetic (numpy only where many edges meet).
"""

from __future__ import annotations

import math
from typing import Any

from weed_core.estimation.ekf import PoseFilter, TruthEstimator
from weed_core.mission.model import Mission
from weed_core.nav.executive import Executive
from weed_core.robot.config import RobotConfig
from weed_core.sensors import Camera, Compass, Gps, Gyro, Noise, Odometry, SonarRing
from weed_core.sim.drive import DriveLike
from weed_core.sim.recorder import (
    ERROR,
    FATAL,
    INFO,
    WARNING,
    CameraFrame,
    CompassReading,
    Event,
    EventKind,
    GpsFix,
    Recorder,
    SonarReading,
    StateSample,
)
from weed_core.world.geoapprox import GeoApprox
from weed_core.world.model import GeofenceWatch, WorldModel
from weed_core.world.raycast import EdgeCache

STATE_RATE_HZ = 10.0  # state samples to the recorder
# The drivers' heat (each motor's I^2 dt) is loaded every control step; their temperatures and
# derating levels move at 5 Hz (time constant ~20 min: the span's mean power is exact enough).
THERMAL_PERIOD_S = 0.2
MOVING_FRAME_PERIOD_S = 1.0  # the camera also looks while the robot moves
GEOFENCE_PERIOD_S = 0.5
CALLBACK_PERIOD_S = 10.0  # progress and cancel, simulated seconds
CLEARANCE_WATCH_M = 6.0  # clearance is measured exactly when this close, m
BODY_RADIUS_MARGIN_M = 0.08  # wheels reach past the pivot triangle's circumcircle, m


class Loop:
    """State of one run; :meth:`run` steps it to the end."""

    executive: Executive

    def __init__(
        self,
        mission: Mission,
        cfg: RobotConfig,
        world: WorldModel,
        geo: GeoApprox,
        robot: DriveLike,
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
        self.identified: dict[str, dict[str, Any]] = {}
        self.detected: set[str] = set()
        self.status = "running"
        self.reason = ""
        self._target_names = {
            t.id: f"{t.name!r} ({t.id})" if t.name and t.name != t.id else t.id
            for t in mission.world.targets
        }
        self.body_radius_m = cfg.pivot_radius_m + BODY_RADIUS_MARGIN_M
        self._progress_f = 0.0

    def emit(self, kind: EventKind, message: str, level: int, data: dict[str, Any]) -> None:
        """Record an event at the current time."""
        self.event_count += 1
        if self.rec is not None:
            self.rec.event(Event(round(self.t, 6), kind, message, level, data))

    def _finish(self, status: str, reason: str, kind: EventKind, msg: str, level: int) -> None:
        self.status, self.reason = status, reason
        self.emit(kind, msg, level, {"reason": reason})

    def _frame(self, x: float, y: float, yaw: float, scan_id: str | None) -> None:
        yaw = math.remainder(yaw, math.tau)  # the plant's yaw keeps counting turns
        seen, glimpsed = self.camera.look(x, y, yaw)
        for tid in seen:
            if tid not in self.identified:
                pose = {"x_m": round(x, 3), "y_m": round(y, 3), "yaw_rad": round(yaw, 4)}
                self.identified[tid] = {"id": tid, "t_s": round(self.t, 3), "pose": pose}
                what = self._target_names.get(tid, tid)
                self.emit("target_identified", f"identified {what}", WARNING, {"id": tid, **pose})
        for tid in glimpsed:
            # Detected (too few pixels to say what it is): logged once, before any identification.
            if tid not in self.detected and tid not in self.identified:
                self.detected.add(tid)
                pose = {"x_m": round(x, 3), "y_m": round(y, 3), "yaw_rad": round(yaw, 4)}
                what = self._target_names.get(tid, tid)
                self.emit("target_detected", f"detected {what}", INFO, {"id": tid, **pose})
        rec = self.rec
        if rec is not None and (scan_id is not None or seen):
            rec.camera(
                CameraFrame(
                    self.t, x, y, yaw, self.camera.hfov_rad, self.camera.range_m, scan_id, seen
                )
            )
        if scan_id is not None:
            self.emit("scan_frame", f"frame at {scan_id}", 1, {"scan_id": scan_id})

    def run(self, progress: Any, cancel: Any) -> None:
        """Step until the mission completes or fails."""
        cfg, robot, est, ex, rec = self.cfg, self.robot, self.est, self.executive, self.rec
        plant, thermal = robot.plant, robot.thermal
        gps, compass, gyro, sonar, odo = (
            self.gps,
            self.compass,
            self.gyro,
            self.sonar,
            self.odometry,
        )
        cache, world = self.cache, self.world
        perfect = isinstance(est, TruthEstimator)
        dt = cfg.dt_s
        budget = self.mission.settings.time_budget_s
        state_every = max(1, round(cfg.control_rate_hz / STATE_RATE_HZ))
        cb_every = max(1, round(CALLBACK_PERIOD_S / dt))
        fence_every = max(1, round(GEOFENCE_PERIOD_S / dt))
        frame_every = max(1, round(MOVING_FRAME_PERIOD_S / dt))
        has_hazards = bool(world.hazards)
        has_sonar = cfg.sonar.count > 0
        refresh2 = cache.refresh_m * cache.refresh_m
        thermal_every = max(1, round(THERMAL_PERIOD_S / dt))
        body_r = self.body_radius_m
        watch = CLEARANCE_WATCH_M + body_r
        last_ranges = sonar.last_m
        gps_sigma = gps.sigma_m
        inside_fence = True
        fence = GeofenceWatch(world)
        derate = thermal.derate_factor
        derate_level = derate
        x, y, yaw = plant.x_m, plant.y_m, plant.yaw_rad
        cache.update(x, y)
        self.emit("mission_start", f"mission {self.mission.name}", INFO, {})
        ex.start(est.x, est.y, est.yaw)
        i = 0
        while True:
            t = i * dt
            self.t = t
            # --- sensors and estimator ---------------------------------------------------
            tw = plant.twist
            gyro_w = tw.w_radps
            pots: tuple[float, float, float] | None = None  # perfect sensing: the true angles
            if not perfect:
                v = plant.wheel_speeds_mps
                pots = odo.pots(plant.module_angles_rad)
                ovx, ovy, ow = odo.twist(v, pots)
                gyro_w = gyro.measure(gyro_w)
                est.predict(ovx, ovy, ow, gyro_w, dt)
            if t + 1e-9 >= gps.next_t_s:
                gx, gy = gps.measure(t, x, y)
                est.update_gps(gx, gy)
                if rec is not None:
                    lat, lon = self.geo.to_geodetic(gx, gy)
                    rec.gps(GpsFix(t, lat, lon, gx, gy, gps_sigma))
            if t + 1e-9 >= compass.next_t_s:
                cy = compass.measure(yaw)
                est.update_compass(cy)
                if rec is not None:
                    rec.compass(CompassReading(t, cy, gyro_w))
            while has_sonar and t + 1e-9 >= sonar.next_t_s:
                idx, bearing, rng = sonar.fire(cache, x, y, yaw)
                if rec is not None:
                    rec.sonar(SonarReading(t, idx, bearing, rng))
            # --- executive -------------------------------------------------------------
            cmd = ex.step(t, est.x, est.y, est.yaw, last_ranges, derate, dt, sonar.version)
            if cmd.frame_scan_id is not None:
                self._frame(x, y, yaw, cmd.frame_scan_id)
            elif i % frame_every == 0 and cmd.mode in ("leg", "avoid"):
                self._frame(x, y, yaw, None)
            if ex.out.status != "running":
                self.status, self.reason = ex.out.status, ex.out.reason
            elif t >= budget:
                self._finish("failed", "budget", "budget_exceeded", "time budget spent", ERROR)
            if self.status != "running":
                self._state(x, y, yaw, cmd.k, cmd.mode)
                break
            # --- robot -----------------------------------------------------------------
            robot.step(cmd.vx_mps, cmd.vy_mps, cmd.w_radps, dt, 1.0, pots, thermal=False)
            nx, ny = plant.x_m, plant.y_m
            ddx, ddy = nx - cache.cx, ny - cache.cy
            moved2 = ddx * ddx + ddy * ddy
            if moved2 > refresh2:
                cache.update(nx, ny)
                moved2 = 0.0
            bound = cache.nearest_m - math.sqrt(moved2)  # lower bound on the clearance
            touching = False
            if bound < watch and (bound < body_r + 0.1 or i % state_every == 0):
                d = cache.distance(nx, ny)
                if d < body_r:  # the robot cannot enter an obstacle: it slides along it
                    nx, ny, d = self._contact(x, y, nx, ny)
                    plant.x_m, plant.y_m = nx, ny
                    self.blocked_s += dt
                    touching = True
                self.min_clearance_m = min(self.min_clearance_m, d - body_r)
            if touching != self._touching:
                self._touching = touching
                if touching:
                    self.contacts += 1
                    pos = {"x_m": round(nx, 2), "y_m": round(ny, 2)}
                    self.emit("contact", "touched an obstacle", WARNING, pos)
            self.distance_m += math.hypot(nx - x, ny - y)
            x, y, yaw = nx, ny, plant.yaw_rad
            if perfect:
                tw = plant.twist
                est.set_truth(x, y, yaw, tw.vx_mps, tw.vy_mps, tw.w_radps)  # type: ignore[union-attr]
            # --- drivers ---------------------------------------------------------------
            ws = plant.wheel_speeds_mps
            thermal.load((ws[0], ws[1], ws[2], ws[3], ws[4], ws[5]), dt)
            if i % thermal_every == 0:
                derate = thermal.advance()
                if derate != derate_level:
                    self._derate_event(derate, derate_level)
                    derate_level = derate
                if thermal.shutdown:
                    self._finish(
                        "failed", "overheated", "shutdown", "motor drivers shut down", FATAL
                    )
            if derate < 1.0:
                self.derated_s += dt
            # --- world -----------------------------------------------------------------
            if has_hazards:
                hz = world.hazard_at(x, y)
                if hz is not None and self.status == "running":
                    self._finish(
                        "failed", "disabled", "disabled", f"entered {hz[1]} {hz[0]}", FATAL
                    )
            if i % fence_every == 0:
                inside = fence.inside(x, y)
                if inside != inside_fence:
                    inside_fence = inside
                    if not inside:
                        pos = {"x_m": round(x, 2), "y_m": round(y, 2)}
                        self.emit("geofence_breach", "left the geofence", ERROR, pos)
            i += 1
            self.steps = i
            if i % state_every == 0:
                self._state(x, y, yaw, cmd.k, cmd.mode)
            if i % cb_every == 0:
                if progress is not None:
                    progress(self._fraction(), i * dt)
                if cancel is not None and cancel():
                    self.t = i * dt
                    self._finish("failed", "cancelled", "mission_end", "cancelled", WARNING)
            if self.status != "running":
                self.t = i * dt
                self._state(x, y, yaw, cmd.k, "done")
                break
        self.t = self.steps * dt
        if self.reason != "cancelled":  # a cancel already recorded its mission_end
            msg = f"mission {self.status}: {self.reason}"
            self.emit("mission_end", msg, INFO if self.status == "completed" else ERROR, {})
        if progress is not None:
            # A run that stopped short reports how far it got, not 100 %.
            progress(1.0 if self.status == "completed" else self._fraction(), self.t)

    def _contact(self, x: float, y: float, nx: float, ny: float) -> tuple[float, float, float]:
        """Return where a step from (x, y) to (nx, ny) ends against an obstacle, and clearance.

        The part of the step into the obstacle (along the normal from its nearest point) is
        removed, so the body slides along it; if the slide still ends inside the body radius (a
        corner, a bend), it is pushed out along the normal there, else the step is undone.
        """
        cache, r = self.cache, self.body_radius_m
        d, px, py = cache.nearest_point(nx, ny)
        ux, uy = (nx - px, ny - py) if d > 1e-9 else (x - px, y - py)
        n = math.hypot(ux, uy)
        if n < 1e-12:
            return x, y, cache.distance(x, y)
        ux, uy = ux / n, uy / n
        mx, my = nx - x, ny - y
        into = mx * ux + my * uy
        if into < 0.0:
            mx, my = mx - into * ux, my - into * uy
        sx, sy = x + mx, y + my
        ds, qx, qy = cache.nearest_point(sx, sy)
        if ds < r:
            if ds > 1e-9:
                sx += (r - ds) * (sx - qx) / ds
                sy += (r - ds) * (sy - qy) / ds
                ds = cache.distance(sx, sy)
            if ds < r - 1e-9:
                return x, y, cache.distance(x, y)
        return sx, sy, ds

    def _derate_event(self, factor: float, before: float) -> None:
        temps = self.robot.thermal.temps_c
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
        temps = self.robot.thermal.temps_c
        peak = max(temps)
        if peak > self.peak_temp_c:
            self.peak_temp_c = peak
        if self.rec is None:
            return
        p = self.robot.plant
        tw = p.twist
        a = p.module_angles_rad
        v = p.wheel_speeds_mps
        out = self.robot.last_output
        ta = out.target_angles_rad if out is not None else (a[0], a[1], a[2])
        est = self.est
        self.rec.state(
            StateSample(
                t_s=self.t,
                x_m=x,
                y_m=y,
                yaw_rad=math.remainder(yaw, math.tau),
                est_x_m=est.x,
                est_y_m=est.y,
                est_yaw_rad=est.yaw,
                vx_mps=tw.vx_mps,
                vy_mps=tw.vy_mps,
                w_radps=tw.w_radps,
                module_angles_rad=(a[0], a[1], a[2]),
                module_target_angles_rad=(ta[0], ta[1], ta[2]),
                wheel_speeds_mps=(v[0], v[1], v[2], v[3], v[4], v[5]),
                driver_temps_c=(temps[0], temps[1], temps[2], temps[3], temps[4], temps[5]),
                derate_factor=self.robot.thermal.derate_factor,
                speed_scale_k=k,
                slip_mps=tw.slip_mps,
                route_index=self.executive.route.index,
                mode=mode,
            )
        )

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
            "targets_identified": sorted(self.identified.values(), key=lambda d: d["t_s"]),
            "avoidances": out.avoidances,
            "min_clearance_m": None if math.isinf(clear) else round(clear, 3),
            "peak_driver_temp_c": round(self.peak_temp_c, 2),
            "derated_time_s": round(self.derated_s, 3),
            "blocked_time_s": round(self.blocked_s, 3),
            "contacts": self.contacts,
        }
