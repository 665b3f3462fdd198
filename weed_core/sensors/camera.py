"""The bullet camera fixed to the body along +x: field of view, Johnson ranges, line of sight.

A target is identified in a frame when it is in the field of view (widened by its angular
size), in line of sight, and spans at least ``identify_px`` pixels across its critical dimension
``sqrt(size_m * height_m)`` (the Johnson criteria: 12 pixels, 6 line pairs); it is detected (seen,
not identified) from ``detect_px`` pixels. Pixels across ``c`` at distance ``d`` are
``2 atan(c / 2d) / ifov`` with ``ifov = hfov / width_px``, so each target has a fixed identify
and detect range, computed once. ``identify_range_m`` caps both.
"""

from __future__ import annotations

import math

from weed_core.geo import wrap_pi
from weed_core.robot.config import CameraConfig
from weed_core.world.model import WorldModel


def johnson_range_m(cfg: CameraConfig, size_m: float, height_m: float, pixels: float) -> float:
    """Return the distance within which a target spans ``pixels`` across its critical size."""
    critical_m = math.sqrt(max(0.0, size_m) * max(0.0, height_m))
    ifov_rad = math.radians(cfg.hfov_deg) / cfg.width_px
    half = pixels * ifov_rad / 2.0
    if critical_m <= 0.0 or half >= math.pi / 2:
        return 0.0
    return critical_m / (2.0 * math.tan(half))


class Camera:
    """Identify and detect targets in a frame taken at a pose."""

    def __init__(self, cfg: CameraConfig, world: WorldModel) -> None:
        self.hfov_rad = math.radians(cfg.hfov_deg)
        self.range_m = cfg.identify_range_m
        self.world = world
        cap = cfg.identify_range_m
        # Per target: (identify range, detect range), each capped by the lens.
        self.ranges_m = [
            (
                min(cap, johnson_range_m(cfg, t.size_m, t.height_m, cfg.identify_px)),
                min(cap, johnson_range_m(cfg, t.size_m, t.height_m, cfg.detect_px)),
            )
            for t in world.targets
        ]
        # What the range test reads of each target, as plain floats: most targets are out of
        # range in a frame, and their attributes are lookups in an instance dict.
        self._near = [
            (t.x_m, t.y_m, r_det * r_det)
            for t, (_, r_det) in zip(world.targets, self.ranges_m, strict=True)
        ]

    def look(
        self, x_m: float, y_m: float, yaw_rad: float
    ) -> tuple[tuple[str, ...], tuple[str, ...]]:
        """Return (ids identified, ids detected but not identified) in a frame at this pose."""
        identified: list[str] = []
        detected: list[str] = []
        half = self.hfov_rad / 2.0
        near, targets, ranges = self._near, self.world.targets, self.ranges_m
        for (tx, ty, r_det2), t, (r_id, _) in zip(near, targets, ranges, strict=True):
            dx, dy = tx - x_m, ty - y_m
            d2 = dx * dx + dy * dy
            if d2 > r_det2:
                continue
            d = math.sqrt(d2)
            # The target counts as in view when any part of it is: widen by its angular size.
            ang = math.atan2(t.size_m / 2.0, d) if d > 0 else math.pi
            if abs(wrap_pi(math.atan2(dy, dx) - yaw_rad)) > half + ang:
                continue
            # Sight ends at the target's near side, so a truck parked against a wall still shows.
            f = max(0.0, 1.0 - (t.size_m / 2.0) / d) if d > 0 else 0.0
            if self.world.line_of_sight(x_m, y_m, x_m + f * dx, y_m + f * dy):
                (identified if d <= r_id else detected).append(t.id)
        return tuple(identified), tuple(detected)
