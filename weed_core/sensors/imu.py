"""Xsens compass (heading with noise and a constant bias) and gyro (rate noise and bias)."""

from __future__ import annotations

import math

from weed_core.geo import wrap_pi
from weed_core.robot.config import CompassConfig
from weed_core.sensors.noise import Noise


class Compass:
    """Heading at ``rate_hz`` as ENU yaw, radians."""

    def __init__(self, cfg: CompassConfig, noise: Noise) -> None:
        self.noise = noise
        self.period_s = 1.0 / cfg.rate_hz
        self.next_t_s = 0.0
        self.sigma_rad = math.radians(cfg.sigma_deg)
        # The compass bias is given clockwise (compass degrees); ENU yaw runs the other way.
        self.bias_rad = -math.radians(cfg.bias_deg) if noise.enabled else 0.0

    def due(self, t_s: float) -> bool:
        """Whether a reading is due at ``t_s``."""
        return t_s + 1e-9 >= self.next_t_s

    def measure(self, yaw_rad: float) -> float:
        """Return the measured yaw and schedule the next reading."""
        self.next_t_s += self.period_s
        return wrap_pi(yaw_rad + self.bias_rad + self.sigma_rad * self.noise.normal())


class Gyro:
    """Body yaw rate every control step, rad/s CCW."""

    def __init__(self, cfg: CompassConfig, noise: Noise) -> None:
        self.noise = noise
        self.sigma = cfg.gyro_sigma_radps
        self.bias = cfg.gyro_bias_radps if noise.enabled else 0.0

    def measure(self, w_radps: float) -> float:
        """Return the measured rate."""
        noise = self.noise
        if not noise.enabled:
            return w_radps
        if not noise.normals:
            noise.refill()
        return w_radps + self.bias + self.sigma * noise.normals.pop()
