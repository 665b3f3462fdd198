"""Planner warnings: the paper's lessons (section 6) as checks on a mission before it runs.

A mission with warnings is still valid and can be simulated, but some are ``severity="error"``:
a leg into a known obstacle or no-go area, or out of the geofence, is a plan that breaks a rule
of the field, and the editor asks before running it. Each names the item and field it is about
in the words the user sees (route names, waypoints numbered from 1 as in the table, ids in
brackets) and carries a position (lat/lon) for the map and the 0-based route and waypoint
indices for tools:

- ``close_waypoints``: consecutive waypoints closer than a few GPS sigmas; the robot chases
  noise between them and zig-zags (qualifying 1).
- ``scan_time``: the primary route's scans take a large share of the time budget.
- ``speed_above_max``: a route's or waypoint's speed is above the robot's maximum; the robot
  drives the maximum, and so do the estimate and the simulator.
- ``over_budget`` / ``tight_budget``: the estimated time exceeds, or nearly fills, the budget.
- ``crosses_obstacle`` / ``crosses_nogo`` / ``leaves_geofence``: a leg, widened by the robot's
  radius, touches a known obstacle or no-go area, or leaves the geofence. World items are the
  simulator's secret and are not checked.
- ``backup_start`` / ``backup_end``: a backup route does not start near the route it backs up
  (``routes[i - 1]``: where the robot is when that one stalls) or does not end at the goal.
- ``interest_outside_geofence`` / ``survey_outside_geofence``: an interest area, the survey
  area or the survey's end reaches out of the geofence; the planner only covers what lies
  inside, so part of the value the user gave cannot be won.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import shapely.errors
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.strtree import STRtree

from weed_core.geo import LocalFrame, distance_m
from weed_core.mission.estimate import (
    BUDGET_RESERVE_FRACTION,
    MissionEstimate,
    RouteEstimate,
    estimate_mission,
    mission_config,
)
from weed_core.mission.model import LatLon, Mission, Route
from weed_core.robot.config import RobotConfig

__all__ = [
    "MissionEstimate",
    "MissionWarning",
    "RouteEstimate",
    "check_mission",
    "estimate_mission",
]

GPS_SIGMAS = 3.0  # waypoints closer than this many GPS sigmas invite zig-zag
SCAN_BUDGET_FRACTION = 0.25  # scans above this share of the budget get a warning
TIGHT_BUDGET_FRACTION = 1.0 - BUDGET_RESERVE_FRACTION  # an estimate above this eats the reserve
ORIGIN_LEG_MIN_M = 0.5  # [m] a first waypoint this close to the origin has no leg to check
BACKUP_CONNECT_M = 25.0  # a backup must start this close to the route it backs up


ERROR_CODES = frozenset({"crosses_obstacle", "crosses_nogo", "leaves_geofence"})


@dataclass(frozen=True)
class MissionWarning:
    """A planner warning: what (code, message), where (item, field) and where on the map.

    ``route`` and ``waypoint`` are 0-based indices (None when the warning is not about one);
    the texts number waypoints from 1. ``severity`` is "error" for the codes in ERROR_CODES.
    """

    code: str
    item: str
    field: str
    message: str
    lat: float
    lon: float
    route: int | None = None
    waypoint: int | None = None
    severity: str = "warning"

    def __post_init__(self) -> None:
        if self.code in ERROR_CODES:
            object.__setattr__(self, "severity", "error")

    def __str__(self) -> str:
        return f"{self.severity}: {self.item}: {self.field or '-'}: {self.message} [{self.code}]"


def route_label(route: Route) -> str:
    """Name a route as the user sees it, with its id in brackets when the two differ."""
    if route.name and route.name != route.id:
        return f"route {route.name!r} ({route.id})"
    return f"route {route.id!r}"


def _route_item(index: int, route: Route) -> str:
    return route_label(route)


def _wp_item(route: Route, i: int) -> str:
    return f"{route_label(route)} waypoint {i + 1}"


def _area_label(kind: str, item_id: str, name: str | None) -> str:
    if name and name != item_id:
        return f"{kind} {name!r} ({item_id})"
    return f"{kind} {item_id!r}"


class _Geometry:
    """A mission's known areas in the local frame, for fast leg tests."""

    def __init__(self, mission: Mission, robot_radius_m: float) -> None:
        self.frame = LocalFrame(mission.origin.lat, mission.origin.lon)
        self.radius_m = robot_radius_m
        self.areas: list[tuple[str, str, BaseGeometry]] = []
        for ob in mission.obstacles:
            shape = self._shape(ob.points, ob.shape == "line", ob.width_m)
            what = _area_label("obstacle", ob.id, ob.name)
            self.areas.append(("crosses_obstacle", what, shape))
        for area in mission.nogo:
            shape = self._shape(area.points, False, 0.0)
            what = _area_label("no-go area", area.id, area.name)
            self.areas.append(("crosses_nogo", what, shape))
        self.tree = STRtree([g for _, _, g in self.areas]) if self.areas else None
        self.fence = self._shape(mission.geofence.points, False, 0.0) if mission.geofence else None

    def local(self, lat: float, lon: float) -> tuple[float, float]:
        return self.frame.to_local(lat, lon)

    def geodetic(self, point: Point) -> tuple[float, float]:
        return self.frame.to_geodetic(point.x, point.y)

    def _shape(self, points: tuple[LatLon, ...], line: bool, width_m: float) -> BaseGeometry:
        xy = [self.local(p.lat, p.lon) for p in points]
        if line:
            return LineString(xy).buffer(width_m / 2.0)
        return Polygon(xy)


def _close_waypoints(mission: Mission, config: RobotConfig) -> list[MissionWarning]:
    if mission.settings.perfect_sensing:
        return []  # no GPS noise to chase
    limit = GPS_SIGMAS * config.gps.sigma_m
    out = []
    for r, route in enumerate(mission.routes):
        for i in range(1, len(route.waypoints)):
            a, b = route.waypoints[i - 1], route.waypoints[i]
            d = distance_m(a.lat, a.lon, b.lat, b.lon)
            if d < limit:
                out.append(
                    MissionWarning(
                        "close_waypoints",
                        _wp_item(route, i),
                        "lat/lon",
                        f"{d:.1f} m from waypoint {i}, under {GPS_SIGMAS:.0f} GPS sigmas "
                        f"({limit:.1f} m): the robot may zig-zag chasing GPS noise",
                        (a.lat + b.lat) / 2.0,
                        (a.lon + b.lon) / 2.0,
                        r,
                        max(i, 0),
                    )
                )
    return out


def _budget(mission: Mission, estimate: MissionEstimate) -> list[MissionWarning]:
    out = []
    route, est = mission.primary, estimate.routes[0]
    budget = estimate.budget_s
    item = _route_item(0, route)
    if est.scan_time_s > SCAN_BUDGET_FRACTION * budget:
        scanning = [w for w in route.waypoints if w.scan is not None]
        out.append(
            MissionWarning(
                "scan_time",
                item,
                "waypoints.scan",
                f"{len(scanning)} scans take {est.scan_time_s:.0f} s, "
                f"{100 * est.scan_time_s / budget:.0f}% of the {budget:.0f} s budget",
                scanning[0].lat,
                scanning[0].lon,
                0,
            )
        )
    total = est.total_time_s
    if total > budget:
        index = next(i for i, t in enumerate(est.arrival_times_s) if t > budget)
        wp = route.waypoints[index]
        out.append(
            MissionWarning(
                "over_budget",
                "settings",
                "time_budget_s",
                f"estimated {total:.0f} s is over the {budget:.0f} s budget; "
                f"time runs out near waypoint {index + 1} of {route_label(route)}",
                wp.lat,
                wp.lon,
                0,
                index,
            )
        )
    elif total > TIGHT_BUDGET_FRACTION * budget:
        last = route.waypoints[-1]
        out.append(
            MissionWarning(
                "tight_budget",
                "settings",
                "time_budget_s",
                f"estimated {total:.0f} s is {100 * total / budget:.0f}% of the "
                f"{budget:.0f} s budget: little margin for avoidance and backups",
                last.lat,
                last.lon,
            )
        )
    return out


def _crossings(mission: Mission, geo: _Geometry) -> list[MissionWarning]:
    out = []
    for r, route in enumerate(mission.routes):
        xy = [geo.local(w.lat, w.lon) for w in route.waypoints]
        legs: list[tuple[int, BaseGeometry]] = [
            (i, LineString([xy[i - 1], xy[i]])) for i in range(1, len(xy))
        ]
        # The robot starts at the origin (local 0, 0) and drives to the primary's first point.
        if r == 0 and math.hypot(*xy[0]) > ORIGIN_LEG_MIN_M:
            legs.insert(0, (-1, LineString([(0.0, 0.0), xy[0]])))  # -1: from the origin
        if not legs:
            legs = [(0, Point(xy[0]))]
        for i, leg in legs:
            swept = leg.buffer(geo.radius_m)
            item = _wp_item(route, max(i, 0))
            name = (
                "the leg from the origin to waypoint 1" if i < 0 else f"the leg to waypoint {i + 1}"
            )
            hits = geo.tree.query(swept, predicate="intersects") if geo.tree is not None else []
            for k in sorted(int(h) for h in hits):
                code, what, area = geo.areas[k]
                lat, lon = geo.geodetic(_overlap_point(swept, area))
                verb = "passes through" if code == "crosses_obstacle" else "enters"
                out.append(
                    MissionWarning(
                        code,
                        item,
                        "lat/lon",
                        f"{name} {verb} {what}",
                        lat,
                        lon,
                        r,
                        max(i, 0),
                    )
                )
            if geo.fence is not None and not geo.fence.contains(leg):
                lat, lon = geo.geodetic(_exit_point(leg, geo.fence))
                out.append(
                    MissionWarning(
                        "leaves_geofence",
                        item,
                        "lat/lon",
                        f"{name} leaves the geofence",
                        lat,
                        lon,
                        r,
                        max(i, 0),
                    )
                )
    return out


def _overlap_point(swept: BaseGeometry, area: BaseGeometry) -> Point:
    """Return a point where a leg's swept band meets an area (the band's own when GEOS cannot).

    The model refuses areas below its resolution, but GEOS can still fail on an intersection
    of nearly touching shapes; the warning then points at the band, which meets the area.
    """
    try:
        overlap = swept.intersection(area)
    except shapely.errors.GEOSException:
        overlap = None
    if overlap is None or overlap.is_empty:
        return swept.representative_point()
    return overlap.representative_point()


def _exit_point(leg: BaseGeometry, fence: BaseGeometry) -> Point:
    """Return where a leg first leaves the fence (its start if it starts outside)."""
    start = Point(leg.coords[0])
    if not fence.contains(start):
        return start
    crossing = leg.intersection(fence.exterior)
    points = [Point(c) for g in getattr(crossing, "geoms", [crossing]) for c in g.coords]
    return min(points, key=leg.project) if points else start


def _backups(mission: Mission, geo: _Geometry) -> list[MissionWarning]:
    out = []
    goal = mission.primary.waypoints[-1]
    for r in range(1, len(mission.routes)):
        route, backed = mission.routes[r], mission.routes[r - 1]
        path_xy = [geo.local(w.lat, w.lon) for w in backed.waypoints]
        path = LineString(path_xy) if len(path_xy) > 1 else Point(path_xy[0])
        start = route.waypoints[0]
        gap = path.distance(Point(geo.local(start.lat, start.lon)))
        if gap > BACKUP_CONNECT_M:
            out.append(
                MissionWarning(
                    "backup_start",
                    _wp_item(route, 0),
                    "lat/lon",
                    f"starts {gap:.0f} m from {route_label(backed)} it backs up (over "
                    f"{BACKUP_CONNECT_M:.0f} m): the robot would cross unplanned ground",
                    start.lat,
                    start.lon,
                    r,
                    0,
                )
            )
        end = route.waypoints[-1]
        miss = distance_m(end.lat, end.lon, goal.lat, goal.lon)
        if miss > BACKUP_CONNECT_M:
            out.append(
                MissionWarning(
                    "backup_end",
                    _wp_item(route, len(route.waypoints) - 1),
                    "lat/lon",
                    f"ends {miss:.0f} m from the primary route's goal",
                    end.lat,
                    end.lon,
                    r,
                    len(route.waypoints) - 1,
                )
            )
    return out


def _planner_areas(mission: Mission, geo: _Geometry) -> list[MissionWarning]:
    """Warn about planner inputs (interest areas, survey area and end) outside the geofence."""
    fence = geo.fence
    if fence is None:
        return []
    out = []
    items: list[tuple[str, str, str, tuple[LatLon, ...]]] = [
        (
            "interest_outside_geofence",
            _area_label("interest area", a.id, a.name),
            "points",
            a.points,
        )
        for a in mission.interest_areas
    ]
    survey = mission.survey
    if survey is not None and survey.area is not None:
        items.append(("survey_outside_geofence", "survey", "area", survey.area))
    for code, item, field, points in items:
        area = geo._shape(points, False, 0.0)
        if fence.contains(area):
            continue
        outside = area.difference(fence)
        share = outside.area / area.area if area.area > 0 else 1.0
        lat, lon = geo.geodetic(
            outside.representative_point() if not outside.is_empty else area.centroid
        )
        out.append(
            MissionWarning(
                code,
                item,
                field,
                f"{100 * share:.0f}% of it lies outside the geofence; the planner covers only "
                "the part inside",
                lat,
                lon,
            )
        )
    if survey is not None and survey.end is not None:
        end = Point(geo.local(survey.end.lat, survey.end.lon))
        if not fence.contains(end):
            out.append(
                MissionWarning(
                    "survey_outside_geofence",
                    "survey",
                    "end",
                    "the survey's end point lies outside the geofence",
                    survey.end.lat,
                    survey.end.lon,
                )
            )
    return out


def _speeds(mission: Mission, config: RobotConfig) -> list[MissionWarning]:
    """Warn of planned speeds above the robot's maximum, as a file import's clamp note does."""
    top = config.maximum_speed_mps
    out = []

    def note(
        asked: float, item: str, field: str, lat: float, lon: float, r: int, i: int | None
    ) -> None:
        out.append(
            MissionWarning(
                "speed_above_max",
                item,
                field,
                f"speed {asked:g} m/s is above the robot's {top:g} m/s maximum; it drives "
                f"{top:g} m/s (the estimate and the simulation use {top:g} m/s)",
                lat,
                lon,
                r,
                i,
            )
        )

    for r, route in enumerate(mission.routes):
        first = route.waypoints[0]
        if not isinstance(route.speed, str) and route.speed > top:
            note(float(route.speed), route_label(route), "speed", first.lat, first.lon, r, None)
        for i, wp in enumerate(route.waypoints):
            if wp.speed_mps is not None and wp.speed_mps > top:
                note(wp.speed_mps, _wp_item(route, i), "speed_mps", wp.lat, wp.lon, r, i)
    return out


def check_mission(mission: Mission, config: RobotConfig | None = None) -> list[MissionWarning]:
    """Return the planner warnings of a mission (an empty list when it looks sound)."""
    cfg = mission_config(mission, config)
    robot_radius_m = cfg.pivot_radius_m + cfg.module_track_m / 2.0
    geo = _Geometry(mission, robot_radius_m)
    estimate = estimate_mission(mission, config)
    warnings = _close_waypoints(mission, cfg)
    warnings += _speeds(mission, cfg)
    warnings += _budget(mission, estimate)
    warnings += _crossings(mission, geo)
    warnings += _backups(mission, geo)
    warnings += _planner_areas(mission, geo)
    # Errors first: they are what must be fixed before a run.
    return sorted(warnings, key=lambda w: w.severity != "error")
