"""The state sample of one instant: the robot's truth, its estimate and its drive, for the log.

Built at the state rate (10 Hz) only when a recorder is attached; the replay's plots and the
Foxglove panels read these fields.
"""

from __future__ import annotations

import math

from weed_core.estimation.ekf import PoseFilter, TruthEstimator
from weed_core.robot.drive import Robot
from weed_core.sim.recorder import StateSample


def state_sample(
    t_s: float,
    pose: tuple[float, float, float],
    robot: Robot,
    est: PoseFilter | TruthEstimator,
    k: float,
    mode: str,
    route_index: int,
) -> StateSample:
    """Return the sample at ``t_s`` of a robot at the true ``pose`` (x m, y m, yaw rad, ENU).

    ``k`` is the executive's sonar speed scale, ``mode`` its mode ("leg", "avoid", "scan",
    "pause", "done") and ``route_index`` the route being driven (0 the primary). The robot is
    the concrete :class:`Robot`, whose plain fields compiled code reads without building the
    ``twist`` and ``last_output`` objects.
    """
    x, y, yaw = pose
    p = robot.plant
    thermal = robot.thermal
    c = thermal.temps_c  # a list: the sample keeps a copy
    return StateSample(
        t_s=t_s,
        x_m=x,
        y_m=y,
        yaw_rad=math.remainder(yaw, math.tau),
        est_x_m=est.x,
        est_y_m=est.y,
        est_yaw_rad=est.yaw,
        vx_mps=p.vx_mps,
        vy_mps=p.vy_mps,
        w_radps=p.w_radps,
        module_angles_rad=p.module_angles_rad,
        module_target_angles_rad=robot.target_angles_rad(),
        wheel_speeds_mps=p.wheel_speeds_mps,
        driver_temps_c=(c[0], c[1], c[2], c[3], c[4], c[5]),
        derate_factor=thermal.derate_factor,
        speed_scale_k=k,
        slip_mps=p.slip_mps,
        route_index=route_index,
        mode=mode,
    )
