"""Wheel encoders and module potentiometers, and the odometry twist they give.

The odometry twist is the least-squares body twist from the three module pivot velocities
(module speed = mean of its two wheels, along the potentiometer angle). For pivots on an
equilateral triangle about the centroid the normal matrix is diagonal, diag(3, 3, 3 r^2),
so the pseudo-inverse reduces to three sums and needs no matrix code in the hot loop.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from weed_core.robot.config import OdometryConfig
from weed_core.sensors.noise import Noise


class Odometry:
    """Noisy wheel speeds and module angles, turned into a body twist (vx, vy, w)."""

    def __init__(
        self, cfg: OdometryConfig, pivots_m: Sequence[tuple[float, float]], noise: Noise
    ) -> None:
        self.noise = noise
        self.frac = cfg.wheel_speed_sigma_frac
        self.pot_sigma = cfg.pot_sigma_rad
        self.pivots = [(float(px), float(py)) for px, py in pivots_m]
        self._inv_rr = 1.0 / sum(px * px + py * py for px, py in self.pivots)

    def twist(
        self, wheel_speeds_mps: Sequence[float], module_angles_rad: Sequence[float]
    ) -> tuple[float, float, float]:
        """Return the body twist (vx m/s, vy m/s, w rad/s) measured from wheels and pots."""
        n = self.noise.normal
        f = self.frac
        sx = sy = sw = 0.0
        for i, (px, py) in enumerate(self.pivots):
            vl = wheel_speeds_mps[2 * i] * (1.0 + f * n())
            vr = wheel_speeds_mps[2 * i + 1] * (1.0 + f * n())
            a = module_angles_rad[i] + self.pot_sigma * n()
            s = 0.5 * (vl + vr)
            ux, uy = s * math.cos(a), s * math.sin(a)
            sx += ux
            sy += uy
            sw += px * uy - py * ux
        return sx / 3.0, sy / 3.0, sw * self._inv_rr
