"""Run a mission in closed loop: world, sensors, estimator, executive and the robot core.

:func:`run` is a pure function of (mission, seed, config): every random draw comes from one
generator seeded with ``seed``, and wall-clock time only enters ``wall_time_s`` in the summary.
The loop runs at the robot's control rate (50 Hz); sensors fire at their own rates inside it.
The robot starts at the mission origin facing its first waypoint.
"""

from __future__ import annotations

import math
import time
from typing import Any

from weed_core.estimation.ekf import PoseFilter, TruthEstimator
from weed_core.geo import LocalFrame
from weed_core.mission.formats.geojson import to_feature_collection
from weed_core.mission.model import Mission
from weed_core.nav.executive import Executive
from weed_core.nav.routes import local_routes
from weed_core.robot.config import RobotConfig
from weed_core.sensors import Camera, Compass, Gps, Gyro, Noise, Odometry, SonarRing
from weed_core.sim.drive import make_robot
from weed_core.sim.loop import CancelFn, Loop, ProgressFn
from weed_core.sim.recorder import Recorder, RunHeader
from weed_core.sim.result import RunResult
from weed_core.world.geoapprox import GeoApprox
from weed_core.world.model import build_world
from weed_core.world.raycast import EdgeCache


def effective_config(mission: Mission, config: RobotConfig | None) -> RobotConfig:
    """Return a run's robot config: the given one (or defaults) plus the mission's overrides."""
    base = config if config is not None else RobotConfig()
    return base.with_overrides(mission.settings.robot) if mission.settings.robot else base


def run(
    mission: Mission,
    seed: int = 0,
    config: RobotConfig | None = None,
    recorder: Recorder | None = None,
    progress: ProgressFn | None = None,
    cancel: CancelFn | None = None,
) -> RunResult:
    """Simulate ``mission`` with ``seed``; stream samples to ``recorder``; return the result.

    ``progress(fraction, sim_time_s)`` is called a few times per simulated minute;
    ``cancel()`` is polled as often and ends the run with reason ``cancelled`` when True.
    """
    wall0 = time.perf_counter()
    cfg = effective_config(mission, config)
    frame = LocalFrame(mission.origin.lat, mission.origin.lon)
    world = build_world(mission, frame)
    routes = local_routes(mission, frame, cfg)
    perfect = mission.settings.perfect_sensing
    noise = Noise(seed, enabled=not perfect)

    first = next(
        (w for w in routes[0].waypoints if math.hypot(w.x_m, w.y_m) > 1.0),
        routes[0].waypoints[-1],
    )
    yaw0 = math.atan2(first.y_m, first.x_m)
    robot = make_robot(cfg, 0.0, 0.0, yaw0)
    sonar = SonarRing(cfg.sonar, noise)
    gps = Gps(cfg.gps, noise)
    cmp_cfg = cfg.compass
    estimator: PoseFilter | TruthEstimator
    if perfect:
        estimator = TruthEstimator(0.0, 0.0, yaw0)
    else:
        estimator = PoseFilter(
            0.0,
            0.0,
            yaw0,
            gps_sigma_m=gps.sigma_m,
            compass_sigma_rad=math.radians(math.hypot(cmp_cfg.sigma_deg, cmp_cfg.bias_deg)),
        )
    cache = EdgeCache(
        world.ex1,
        world.ey1,
        world.ex2,
        world.ey2,
        radius_m=cfg.sonar.max_range_m + 4.0,
        refresh_m=3.0,
    )
    loop = Loop(
        mission=mission,
        cfg=cfg,
        world=world,
        geo=GeoApprox(frame, world.extent_m),
        robot=robot,
        noise=noise,
        sonar=sonar,
        gps=gps,
        compass=Compass(cmp_cfg, noise),
        gyro=Gyro(cmp_cfg, noise),
        odometry=Odometry(cfg.odometry, cfg.module_pivots_m, noise),
        camera=Camera(cfg.camera, world),
        estimator=estimator,
        cache=cache,
        recorder=recorder,
    )
    loop.executive = Executive(
        mission,
        routes,
        cfg,
        frame,
        noise,
        loop.emit,
        world.known_path_clear,
        sonar.bearings_rad,
    )
    if recorder is not None:
        recorder.begin(
            RunHeader(
                mission=mission.model_dump(mode="json"),
                robot_config=cfg.model_dump(mode="json"),
                seed=seed,
                origin_lat=mission.origin.lat,
                origin_lon=mission.origin.lon,
                mission_geojson=to_feature_collection(mission),
                extra={"perfect_sensing": perfect, "control_rate_hz": cfg.control_rate_hz},
            )
        )
    loop.run(progress, cancel)
    summary: dict[str, Any] = loop.summary(time.perf_counter() - wall0)
    if recorder is not None:
        recorder.end(summary)
    # Where the robot ended, local metres: campaigns map where failed runs stopped.
    end = {"end_x_m": robot.plant.x_m, "end_y_m": robot.plant.y_m}
    return RunResult(summary=summary, steps=loop.steps, events=loop.event_count, extra=end)
