"""Distance and time estimates of a mission, the way the navigator will drive it.

Each leg is a straight line driven with a trapezoidal speed profile (the paper's linear
trajectories with parabolic blends): accelerate at the robot's blend acceleration
``max_body_accel_mps2``, cruise at the leg's speed, decelerate to a stop at the waypoint. Then
the waypoint's pause and its scan (sweep / rate) are added.

The simulator starts the robot at the mission origin (home), so the primary route's estimate
starts there too and includes the drive from the origin to its first waypoint (QGC counts
that leg for rovers as well). A backup route starts wherever the primary was given up, which
is not known ahead, so its estimate starts on its own first waypoint.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from weed_core.geo import distance_m
from weed_core.mission.model import Mission, Route
from weed_core.robot.config import RobotConfig

# The share of the time budget a plan keeps in reserve for avoidance, backups and slow going:
# the Checks' "little margin" warning starts where an estimate eats into it, and a campaign's
# ``within_budget_rate`` counts the runs that finished with it left.
BUDGET_RESERVE_FRACTION = 0.2


def leg_time_s(length_m: float, speed_mps: float, accel_mps2: float) -> float:
    """Time to drive a leg from standstill to standstill with a trapezoidal speed profile, s.

    >>> leg_time_s(10.0, 1.0, 1.0)  # 1 s up, 9 m cruise, 1 s down
    11.0
    >>> round(leg_time_s(0.5, 1.0, 1.0), 6)  # too short to reach cruise: a triangle
    1.414214
    """
    if length_m <= 0.0:
        return 0.0
    if length_m >= speed_mps * speed_mps / accel_mps2:
        return length_m / speed_mps + speed_mps / accel_mps2
    return 2.0 * math.sqrt(length_m / accel_mps2)


@dataclass(frozen=True)
class RouteEstimate:
    """Distance and time of one route: driving, pauses and scans, plus cumulative times."""

    route_id: str
    distance_m: float
    drive_time_s: float
    pause_time_s: float
    scan_time_s: float
    arrival_times_s: tuple[float, ...]  # time each waypoint is left (after pause and scan)
    from_origin_m: float = 0.0  # the leg from the origin to the first waypoint, m (in distance_m)
    total_time_s: float = field(init=False)  # drive, pause and scan time together, s

    def __post_init__(self) -> None:
        # a field, not a property, so dataclasses.asdict (the web API's JSON) carries it
        total = self.drive_time_s + self.pause_time_s + self.scan_time_s
        object.__setattr__(self, "total_time_s", total)


@dataclass(frozen=True)
class MissionEstimate:
    """Per-route estimates and the primary route's time against the budget."""

    routes: tuple[RouteEstimate, ...]
    budget_s: float
    total_time_s: float = field(init=False)  # the primary route driven to the end, s
    budget_fraction: float = field(init=False)  # total over budget; 1.0 = exactly the budget

    def __post_init__(self) -> None:
        total = self.routes[0].total_time_s
        object.__setattr__(self, "total_time_s", total)
        object.__setattr__(self, "budget_fraction", total / self.budget_s)


def mission_config(mission: Mission, config: RobotConfig | None = None) -> RobotConfig:
    """Return the robot config a mission runs with: the given one or defaults, plus overrides."""
    base = config if config is not None else RobotConfig()
    return base.with_overrides(mission.settings.robot) if mission.settings.robot else base


def estimate_route(
    mission: Mission, route: Route, config: RobotConfig, from_origin: bool = False
) -> RouteEstimate:
    """Estimate one route from standstill: at the origin when ``from_origin``, else at its start."""
    # The speeds the robot will drive: a planned speed above its maximum is driven at it.
    top = config.drivable_speed_mps
    speed = top(
        mission.route_speed_mps(route, config.conservative_speed_mps, config.maximum_speed_mps)
    )
    accel = config.max_body_accel_mps2
    total_distance = drive = pause = scan = 0.0
    clock = 0.0
    left: list[float] = []
    start = mission.origin
    first = route.waypoints[0]
    origin_leg = distance_m(start.lat, start.lon, first.lat, first.lon) if from_origin else 0.0
    for i, wp in enumerate(route.waypoints):
        if i > 0 or origin_leg > 0.0:
            prev = route.waypoints[i - 1] if i > 0 else start
            length = distance_m(prev.lat, prev.lon, wp.lat, wp.lon)
            t = leg_time_s(length, speed, accel)
            total_distance += length
            drive += t
            clock += t
        pause += wp.pause_s
        clock += wp.pause_s
        if wp.scan is not None:
            scan += wp.scan.duration_s
            clock += wp.scan.duration_s
        left.append(clock)
        if wp.speed_mps is not None:
            speed = top(wp.speed_mps)  # applies from this waypoint on
    return RouteEstimate(route.id, total_distance, drive, pause, scan, tuple(left), origin_leg)


def estimate_mission(mission: Mission, config: RobotConfig | None = None) -> MissionEstimate:
    """Estimate every route's distance and time, and the mission's time against its budget."""
    cfg = mission_config(mission, config)
    routes = tuple(estimate_route(mission, r, cfg, i == 0) for i, r in enumerate(mission.routes))
    return MissionEstimate(routes, mission.settings.time_budget_s)
