"""The state sample of one instant: the robot's truth, its estimate and its drive, for the log.

Built at the state rate (10 Hz) only when a recorder is attached; the replay's plots and the
Foxglove panels read these fields.
"""

from __future__ import annotations

import math

from weed_core.estimation.ekf import PoseFilter, TruthEstimator
from weed_core.sim.drive import DriveLike
from weed_core.sim.recorder import StateSample


def state_sample(
    t_s: float,
    pose: tuple[float, float, float],
    robot: DriveLike,
    est: PoseFilter | TruthEstimator,
    k: float,
    mode: str,
    route_index: int,
) -> StateSample:
    """Return the sample at ``t_s`` of a robot at the true ``pose`` (x m, y m, yaw rad, ENU).

    ``k`` is the executive's sonar speed scale, ``mode`` its mode ("leg", "avoid", "scan",
    "pause", "done") and ``route_index`` the route being driven (0 the primary).
    """
    x, y, yaw = pose
    p = robot.plant
    temps = robot.thermal.temps_c
    tw = p.twist
    a = p.module_angles_rad
    v = p.wheel_speeds_mps
    out = robot.last_output
    ta = out.target_angles_rad if out is not None else (a[0], a[1], a[2])
    return StateSample(
        t_s=t_s,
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
        derate_factor=robot.thermal.derate_factor,
        speed_scale_k=k,
        slip_mps=tw.slip_mps,
        route_index=route_index,
        mode=mode,
    )
