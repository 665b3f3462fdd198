"""The ICR form of the drive and the paper's special modes, all from the general kinematics.

The paper's path planner asks for a body speed ``V`` and a turn radius ``R`` (``R`` infinite for
a straight line; its Fig. 9). Here ``R > 0`` puts the instantaneous centre of rotation on the
left of the direction of motion (a counter-clockwise turn, ENU); the paper draws Z down and
counts clockwise positive, so its ``(omega, R)`` are both negated here (the products ``omega*R``
agree).

The three modes of section 4, each built from :func:`~weed_core.robot.kinematics.module_targets`
and :func:`~weed_core.robot.kinematics.wheel_speeds` (the tests check them against the paper's
equations term by term):

* :func:`straight_mode` (eq. 5-7): no rotation anywhere; all six wheels run at ``V``;
* :func:`constant_orientation_mode` (eq. 8-10): the body keeps its heading and translates along
  an arc of radius ``R``; every module turns at ``omega = V/R`` (the same steering rate for all),
  with ``v_L,R = omega (R -/+ D/2)`` and ``(v_L + v_R)/2 = V``;
* :func:`rotating_body_mode` (eq. 11-12): the body rotates at ``omega`` about an ICR; module ``i``
  sits at ``R_mod_i = R + A_i`` from it (``A_i`` the pivot from the centroid), its angle is fixed
  relative to the body and its wheels run at ``omega (|R_mod_i| -/+ D/2)``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from weed_core.robot.config import RobotConfig
from weed_core.robot.kinematics import (
    DriveGeometry,
    Float3,
    Float6,
    geometry_of,
    module_targets,
    wheel_speeds,
)


def twist_from_icr(speed_mps: float, radius_m: float, direction_rad: float = 0.0) -> Float3:
    """Return the body twist (vx, vy, w) for speed ``V`` along ``direction`` turning on ``R``.

    The body turns with its path (``w = V/R``): the rotating-body ICR form. ``R = inf`` (or
    ``-inf``) drives straight.
    """
    vx = speed_mps * math.cos(direction_rad)
    vy = speed_mps * math.sin(direction_rad)
    w = 0.0 if math.isinf(radius_m) else speed_mps / radius_m
    return vx, vy, w


def twist_about_point(w_radps: float, icr_x_m: float, icr_y_m: float) -> Float3:
    """Return the body twist that rotates the body at ``w`` about a body-frame point."""
    # The centroid is at -icr from the ICR: v = w x (0 - icr) = w * (icr_y, -icr_x).
    return w_radps * icr_y_m, -w_radps * icr_x_m, w_radps


def icr_of_twist(vx_mps: float, vy_mps: float, w_radps: float) -> tuple[float, float] | None:
    """Return the body-frame ICR of a twist, or None when it does not rotate (ICR at infinity)."""
    if w_radps == 0.0:
        return None
    return -vy_mps / w_radps, vx_mps / w_radps


class ModeDrive(NamedTuple):
    """A special mode's module and wheel set-points.

    ``twist`` (vx, vy, w) of the body; ``module_angles_rad`` and ``module_speeds_mps`` (signed);
    ``steer_rates_radps`` relative to the body; ``wheel_speeds_mps`` v1..v6;
    ``module_radii_m`` each module's distance from the ICR (inf when straight).
    """

    twist: Float3
    module_angles_rad: Float3
    module_speeds_mps: Float3
    steer_rates_radps: Float3
    wheel_speeds_mps: Float6
    module_radii_m: Float3


def straight_mode(
    config: RobotConfig | DriveGeometry, speed_mps: float, direction_rad: float = 0.0
) -> ModeDrive:
    """Drive straight at ``V`` in a body-frame direction, body not rotating (eq. 5-7)."""
    vx, vy, w = twist_from_icr(speed_mps, math.inf, direction_rad)
    t = module_targets(config, vx, vy, w)
    wheels = wheel_speeds(config, t.speeds_mps, 0.0)
    inf = math.inf
    return ModeDrive((vx, vy, w), t.angles_rad, t.speeds_mps, (0.0, 0.0, 0.0), wheels, (inf,) * 3)


def constant_orientation_mode(
    config: RobotConfig | DriveGeometry,
    speed_mps: float,
    radius_m: float,
    direction_rad: float = 0.0,
) -> ModeDrive:
    """Translate along an arc of radius ``R`` while the body keeps its heading (eq. 8-10).

    ``direction_rad`` is the present direction of motion in the body frame; it turns at
    ``V/R``, so every module steers at that rate while the body rate is zero.
    """
    vx, vy, _ = twist_from_icr(speed_mps, radius_m, direction_rad)
    t = module_targets(config, vx, vy, 0.0)
    rate = 0.0 if math.isinf(radius_m) else speed_mps / radius_m
    rates = (rate, rate, rate)
    # A flipped module drives backwards, but it still turns with the direction of motion.
    wheels = wheel_speeds(config, t.speeds_mps, 0.0, rates)
    r = abs(radius_m)
    return ModeDrive((vx, vy, 0.0), t.angles_rad, t.speeds_mps, rates, wheels, (r, r, r))


def rotating_body_mode(
    config: RobotConfig | DriveGeometry, w_radps: float, icr_x_m: float, icr_y_m: float
) -> ModeDrive:
    """Rotate the body at ``w`` about a body-frame ICR; module angles fixed (eq. 11-12)."""
    g = geometry_of(config)
    twist = twist_about_point(w_radps, icr_x_m, icr_y_m)
    t = module_targets(g, *twist)
    wheels = wheel_speeds(g, t.speeds_mps, w_radps)
    radii = tuple(
        math.hypot(g.pivots_x_m[i] - icr_x_m, g.pivots_y_m[i] - icr_y_m) for i in range(3)
    )
    return ModeDrive(
        twist,
        t.angles_rad,
        t.speeds_mps,
        (0.0, 0.0, 0.0),
        wheels,
        (radii[0], radii[1], radii[2]),
    )
