"""Six Devantech SRF02 sonars around the body, fired in turn (65 ms per ranging).

Each ranging casts ``rays_per_beam`` rays across the beam's cone from the sensor's mount on the
body's rim and takes the nearest hit (the usual Gazebo sonar model), adds noise and clamps to
the sensor's limits; no hit within maximum range gives None (no echo).
"""

from __future__ import annotations

import math
from typing import Final

from weed_core.robot.config import SonarConfig
from weed_core.sensors.noise import Noise
from weed_core.world.raycast import EdgeCache, cast_rays

MOUNT_RADIUS_M: Final = 0.2  # sensors sit on the body's rim, m (assumption)


class SonarRing:
    """The ring: :meth:`due` says when the next sensor fires, :meth:`fire` ranges it."""

    def __init__(self, cfg: SonarConfig, noise: Noise) -> None:
        self.cfg = cfg
        self.noise = noise
        n = cfg.count
        self.bearings_rad = [
            math.remainder(math.radians(cfg.first_mount_deg) + 2.0 * math.pi * i / n, math.tau)
            for i in range(n)
        ]
        half = math.radians(cfg.beam_width_deg) / 2.0
        m = cfg.rays_per_beam
        offs = [0.0] if m == 1 else [-half + 2.0 * half * k / (m - 1) for k in range(m)]
        self._co = [math.cos(o) for o in offs]
        self._so = [math.sin(o) for o in offs]
        self.next_index = 0
        self.next_t_s = 0.0
        self.last_m: list[float | None] = [None] * n  # latest range of each sensor
        self.version = 0  # counts rangings, so readers can tell when last_m changed
        # The numbers fire() reads, as plain values: a pydantic model's are Python lookups.
        self._count, self._period_s = cfg.count, cfg.ranging_time_s
        self._min_m, self._max_m = cfg.min_range_m, cfg.max_range_m
        self._sigma_m = cfg.noise_sigma_m

    def due(self, t_s: float) -> bool:
        """Whether a ranging completes by ``t_s``."""
        return self.cfg.count > 0 and t_s + 1e-9 >= self.next_t_s

    def fire(
        self, cache: EdgeCache, x_m: float, y_m: float, yaw_rad: float
    ) -> tuple[int, float, float | None]:
        """Range the next sensor; return (index, bearing in body rad, range m or None)."""
        i = self.next_index
        self.next_index = (i + 1) % self._count
        self.next_t_s += self._period_s
        b = self.bearings_rad[i]
        a = yaw_rad + b
        ca, sa = math.cos(a), math.sin(a)
        ox, oy = x_m + MOUNT_RADIUS_M * ca, y_m + MOUNT_RADIUS_M * sa
        max_m = self._max_m
        if cache.count == 0 or cache.clearance_bound(ox, oy) > max_m:
            self.last_m[i] = None
            self.version += 1
            return i, b, None
        # Indexed, not zipped: compiled, list indexing is a C primitive and zip is not.
        co, so = self._co, self._so
        cos_d = [ca * co[k] - sa * so[k] for k in range(len(co))]
        sin_d = [sa * co[k] + ca * so[k] for k in range(len(co))]
        hit = cast_rays(cache, ox, oy, cos_d, sin_d, max_m, bound_checked=True)
        if hit is not None:
            hit += self._sigma_m * self.noise.normal()
            hit = min(max(hit, self._min_m), max_m)
        self.last_m[i] = hit
        self.version += 1
        return i, b, hit
