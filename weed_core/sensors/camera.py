"""The bullet camera fixed to the body along +x: field of view, identify range, line of sight."""

from __future__ import annotations

import math

from weed_core.geo import wrap_pi
from weed_core.robot.config import CameraConfig
from weed_core.world.model import WorldModel


class Camera:
    """Identify targets in a frame taken at a pose."""

    def __init__(self, cfg: CameraConfig, world: WorldModel) -> None:
        self.hfov_rad = math.radians(cfg.hfov_deg)
        self.range_m = cfg.identify_range_m
        self.world = world

    def look(self, x_m: float, y_m: float, yaw_rad: float) -> tuple[str, ...]:
        """Return the ids of targets inside the field of view, in range and in sight."""
        seen = []
        r2 = self.range_m * self.range_m
        half = self.hfov_rad / 2.0
        for t in self.world.targets:
            dx, dy = t.x_m - x_m, t.y_m - y_m
            d2 = dx * dx + dy * dy
            if d2 > r2:
                continue
            d = math.sqrt(d2)
            # The target counts as in view when any part of it is: widen by its angular size.
            ang = math.atan2(t.size_m / 2.0, d) if d > 0 else math.pi
            if abs(wrap_pi(math.atan2(dy, dx) - yaw_rad)) > half + ang:
                continue
            # Sight ends at the target's near side, so a truck parked against a wall still shows.
            f = max(0.0, 1.0 - (t.size_m / 2.0) / d) if d > 0 else 0.0
            if self.world.line_of_sight(x_m, y_m, x_m + f * dx, y_m + f * dy):
                seen.append(t.id)
        return tuple(seen)
