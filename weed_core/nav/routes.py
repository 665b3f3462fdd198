"""Routes in the local frame with each waypoint's heading mode and speed resolved."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from weed_core.geo import LocalFrame
from weed_core.mission.model import HeadingMode, Mission, Scan
from weed_core.robot.config import RobotConfig


@dataclass(frozen=True)
class LocalWaypoint:
    """A waypoint in metres; ``heading`` and ``speed_mps`` apply to the leg that leaves it."""

    x_m: float
    y_m: float
    name: str
    pause_s: float
    scan: Scan | None
    heading: HeadingMode
    speed_mps: float


@dataclass(frozen=True)
class LocalRoute:
    """A route in metres; ``heading`` and ``speed_mps`` apply to the first leg."""

    index: int
    id: str
    heading: HeadingMode
    speed_mps: float
    waypoints: tuple[LocalWaypoint, ...]
    name: str = ""  # the name the user sees; events say it, with the id

    @property
    def label(self) -> str:
        """Name the route as the user sees it, its id in brackets when the two differ."""
        return f"{self.name} ({self.id})" if self.name and self.name != self.id else self.id


def local_routes(mission: Mission, frame: LocalFrame, config: RobotConfig) -> list[LocalRoute]:
    """Convert every route to the local frame, carrying heading and speed forward."""
    out = []
    for i, r in enumerate(mission.routes):
        # Planned speeds above the robot's maximum are driven at the maximum (the checks say so).
        top = config.drivable_speed_mps
        speed = top(
            mission.route_speed_mps(r, config.conservative_speed_mps, config.maximum_speed_mps)
        )
        heading: HeadingMode = r.heading
        first = (heading, speed)
        wps = []
        for w in r.waypoints:
            heading = w.heading or heading
            speed = top(w.speed_mps) if w.speed_mps else speed
            x, y = frame.to_local(w.lat, w.lon)
            wps.append(LocalWaypoint(x, y, w.name, w.pause_s, w.scan, heading, speed))
        out.append(LocalRoute(i, r.id, first[0], first[1], tuple(wps), name=r.name))
    return out


def rejoin_index(
    route: LocalRoute,
    x_m: float,
    y_m: float,
    blocked_xy: tuple[float, float] | None,
    path_clear: Callable[[float, float, float, float], bool],
) -> int:
    """Pick where to join a backup route from (x, y).

    The nearest waypoint whose straight path crosses nothing the planner knows of and which does
    not lie towards the goal that just stalled (within 60 deg of it: the robot has learnt that
    way is shut). Falls back to the nearest waypoint, then to the route's start.
    """
    clear = path_clear
    bad_dir = None
    if blocked_xy is not None:
        bad_dir = math.atan2(blocked_xy[1] - y_m, blocked_xy[0] - x_m)
    best, best_any = (math.inf, -1), (math.inf, 0)
    for j, w in enumerate(route.waypoints):
        d = math.hypot(w.x_m - x_m, w.y_m - y_m)
        best_any = min(best_any, (d, j))
        if bad_dir is not None and d > 5.0:
            off = math.remainder(math.atan2(w.y_m - y_m, w.x_m - x_m) - bad_dir, math.tau)
            if abs(off) < math.radians(60.0):
                continue
        if clear(x_m, y_m, w.x_m, w.y_m):
            best = min(best, (d, j))
    return best[1] if best[1] >= 0 else best_any[1]
