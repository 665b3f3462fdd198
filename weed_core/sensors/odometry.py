"""Wheel encoders and module potentiometers, and the odometry twist they give.

The potentiometer readings (:meth:`Odometry.pots`) are what the robot knows of its module
angles: the steering controller and the odometry both use them.

The odometry twist is the least-squares body twist from the three module pivot velocities
(module speed = mean of its two wheels, along the potentiometer angle). For pivots on an
equilateral triangle about the centroid the normal matrix is diagonal, diag(3, 3, 3 r^2),
so the pseudo-inverse reduces to three sums and needs no matrix code in the hot loop.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from weed_core.robot.config import OdometryConfig
from weed_core.robot.kinematics import Float3, Float6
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
        p0, p1, p2 = self.pivots  # the three, typed: compiled, read without unboxing
        self._pivots3 = ((p0[0], p0[1]), (p1[0], p1[1]), (p2[0], p2[1]))

    def pots(self, module_angles_rad: Float3) -> Float3:
        """Return the three potentiometer readings (rad) of the true module angles, with noise.

        One reading per control step serves both the steering controller and the odometry.
        """
        a = module_angles_rad
        noise = self.noise
        if not noise.enabled:
            return a[0], a[1], a[2]
        if len(noise.normals) < 3:
            noise.refill()
        # list.pop() on the typed list: a C primitive when compiled (a bound method is not).
        nd, ps = noise.normals, self.pot_sigma
        return a[0] + ps * nd.pop(), a[1] + ps * nd.pop(), a[2] + ps * nd.pop()

    def twist(self, wheel_speeds_mps: Float6, pot_angles_rad: Float3) -> Float3:
        """Return the body twist (vx m/s, vy m/s, w rad/s) from noisy encoders and these pots.

        Tuples of floats, not sequences: compiled, a tuple of floats is a C struct, a sequence
        a Python object indexed through Python calls.
        """
        f = self.frac
        v = wheel_speeds_mps
        a0, a1, a2 = pot_angles_rad
        noise = self.noise
        if noise.enabled:
            if len(noise.normals) < 6:
                noise.refill()
            nd = noise.normals
            s0 = 0.5 * (v[0] * (1.0 + f * nd.pop()) + v[1] * (1.0 + f * nd.pop()))
            s1 = 0.5 * (v[2] * (1.0 + f * nd.pop()) + v[3] * (1.0 + f * nd.pop()))
            s2 = 0.5 * (v[4] * (1.0 + f * nd.pop()) + v[5] * (1.0 + f * nd.pop()))
        else:
            s0, s1, s2 = 0.5 * (v[0] + v[1]), 0.5 * (v[2] + v[3]), 0.5 * (v[4] + v[5])
        u0x, u0y = s0 * math.cos(a0), s0 * math.sin(a0)
        u1x, u1y = s1 * math.cos(a1), s1 * math.sin(a1)
        u2x, u2y = s2 * math.cos(a2), s2 * math.sin(a2)
        (p0x, p0y), (p1x, p1y), (p2x, p2y) = self._pivots3
        sw = p0x * u0y - p0y * u0x + p1x * u1y - p1y * u1x + p2x * u2y - p2y * u2x
        return (u0x + u1x + u2x) / 3.0, (u0y + u1y + u2y) / 3.0, sw * self._inv_rr
