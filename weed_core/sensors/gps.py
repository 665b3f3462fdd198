"""GPS receiver: white noise plus a first-order Gauss-Markov bias per axis (tau ~ 60 s)."""

from __future__ import annotations

import math

from weed_core.robot.config import GpsConfig
from weed_core.sensors.noise import Noise


class Gps:
    """Produce fixes at ``rate_hz``; call :meth:`due` each step and :meth:`measure` when due."""

    def __init__(self, cfg: GpsConfig, noise: Noise) -> None:
        self.cfg = cfg
        self.noise = noise
        self.period_s = 1.0 / cfg.rate_hz
        self.next_t_s = 0.0
        self._phi = math.exp(-self.period_s / cfg.bias_tau_s)
        self._bias_step = cfg.bias_sigma_m * math.sqrt(1.0 - self._phi * self._phi)
        # Start the bias in its steady state so the first minutes are as noisy as the rest.
        self.bias_x = cfg.bias_sigma_m * noise.normal()
        self.bias_y = cfg.bias_sigma_m * noise.normal()
        self.sigma_m = math.hypot(cfg.sigma_m, cfg.bias_sigma_m) if noise.enabled else 0.0

    def due(self, t_s: float) -> bool:
        """Whether a fix is due at ``t_s``."""
        return t_s + 1e-9 >= self.next_t_s

    def measure(self, t_s: float, x_m: float, y_m: float) -> tuple[float, float]:
        """Return the measured (x, y) for a true position and schedule the next fix."""
        self.next_t_s += self.period_s
        n = self.noise
        self.bias_x = self._phi * self.bias_x + self._bias_step * n.normal()
        self.bias_y = self._phi * self.bias_y + self._bias_step * n.normal()
        s = self.cfg.sigma_m
        return x_m + self.bias_x + s * n.normal(), y_m + self.bias_y + s * n.normal()
