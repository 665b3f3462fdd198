"""The planner's map in the local frame: free space, the areas to survey, what blocks the camera.

Known obstacles and no-go areas are grown by the clearance (the robot's radius, pivot circle
plus half a module track, plus a margin) and the geofence is shrunk by it, so a leg that stays in
the free space keeps the robot's whole body clear of everything the mission checks test
(:mod:`weed_core.mission.checks` widens legs by the robot's radius only). Growing uses mitred
joins: a rectangle stays four corners, and a mitred buffer contains the round one. Obstacles
with many vertices (a tree trunk drawn as a circle) are grown as their oriented bounding
rectangle when that is at most 1.6 times the grown area: four corners instead of eight or more,
which is what keeps the visibility graph of a village small.

The camera's line of sight is blocked by known obstacles at least 1 m tall other than fences and
vegetation: the simulator's rule (:mod:`weed_core.world.model`), applied to what the planner
knows.
"""

from __future__ import annotations

from dataclasses import dataclass

import shapely
from shapely.geometry import LineString, Point, Polygon, box
from shapely.geometry.base import BaseGeometry

from weed_core.geo import LocalFrame
from weed_core.mission.model import LatLon, Mission, PointOfInterest
from weed_core.planner.errors import PlanError
from weed_core.world.model import SIGHT_BLOCK_HEIGHT_M

MAX_PLAN_OBSTACLES = 3000  # known obstacles plus no-go areas the planner routes around
NO_FENCE_MARGIN_M = 200.0  # without a geofence: the bounding box of everything, grown by this
_RECT_AREA_RATIO = 1.6  # grow as the oriented rectangle when it is at most this much larger
_SEE_THROUGH = frozenset({"fence", "vegetation"})


@dataclass(frozen=True)
class Blocker:
    """One known item the robot must keep clear of: its label, raw and grown shape, local m."""

    label: str
    raw: BaseGeometry
    grown: Polygon


@dataclass(frozen=True)
class PlanGeometry:
    """Everything geometric the planner needs, metres in the mission's local ENU frame.

    ``free`` is the shrunk geofence less the grown obstacles and no-go areas (prepared);
    ``blocked`` their union with the notches of a concave geofence (prepared): a leg between
    points of free space is clear when it misses it; ``fence`` the shrunk geofence;
    ``survey`` the area to survey within the geofence; ``sight`` the union of obstacles that
    block the camera (None: nothing does); ``footprints`` the union of the raw known obstacles
    (no target stands in one).
    """

    frame: LocalFrame
    clearance_m: float
    blockers: tuple[Blocker, ...]
    free: BaseGeometry
    blocked: BaseGeometry
    fence: Polygon
    survey: BaseGeometry
    sight: BaseGeometry | None
    footprints: BaseGeometry | None

    def local(self, point: LatLon | PointOfInterest) -> tuple[float, float]:
        """Return a position in local metres."""
        return self.frame.to_local(point.lat, point.lon)

    def polygon(self, points: tuple[LatLon, ...]) -> Polygon:
        """Return a lat/lon ring as a local polygon."""
        return Polygon([self.local(p) for p in points])

    def where_blocked(self, x_m: float, y_m: float) -> str:
        """Say why a point is not in free space (inside or too near which item, or the fence)."""
        p = Point(x_m, y_m)
        for b in self.blockers:
            if b.raw.covers(p):
                return f"lies inside {b.label}"
        for b in self.blockers:
            if b.grown.covers(p):
                return f"lies within the {self.clearance_m:.1f} m clearance of {b.label}"
        if not self.fence.covers(p):
            return f"lies outside the geofence shrunk by the {self.clearance_m:.1f} m clearance"
        return "is not in reachable free space"

    def is_free(self, x_m: float, y_m: float) -> bool:
        """Tell whether a point is in free space."""
        return bool(shapely.contains_xy(self.free, x_m, y_m))

    def leg_clear(self, a: tuple[float, float], b: tuple[float, float]) -> bool:
        """Tell whether the straight leg a-b stays in free space."""
        if a == b:
            return self.is_free(*a)
        return not self.blocked.intersects(LineString([a, b])) and self.is_free(*a)


def _label(kind: str, item_id: str, name: str) -> str:
    return f"{kind} {name!r} ({item_id})" if name and name != item_id else f"{kind} {item_id!r}"


def grow(shape: BaseGeometry, clearance_m: float) -> Polygon:
    """Return a shape grown by the clearance, with few corners and containing the round buffer."""
    grown = shape.buffer(clearance_m, join_style="mitre", mitre_limit=2.0)
    if not isinstance(grown, Polygon):  # a line obstacle folded onto itself: take its hull
        grown = grown.convex_hull
    if len(grown.exterior.coords) > 5:
        rect = shapely.oriented_envelope(grown)
        if isinstance(rect, Polygon) and rect.area <= _RECT_AREA_RATIO * grown.area:
            return rect
    return grown  # type: ignore[no-any-return]


def _fence(mission: Mission, frame: LocalFrame) -> Polygon:
    """Return the raw geofence, or the bounding box of the mission's items grown by a margin."""
    if mission.geofence is not None:
        return Polygon([frame.to_local(p.lat, p.lon) for p in mission.geofence.points])
    pts: list[tuple[float, float]] = [(0.0, 0.0)]
    lists = [ob.points for ob in mission.obstacles] + [a.points for a in mission.nogo]
    lists += [a.points for a in mission.interest_areas]
    if mission.survey is not None and mission.survey.area is not None:
        lists.append(mission.survey.area)
    for points in lists:
        pts += [frame.to_local(p.lat, p.lon) for p in points]
    pts += [frame.to_local(p.lat, p.lon) for p in mission.points_of_interest]
    xs, ys = [p[0] for p in pts], [p[1] for p in pts]
    m = NO_FENCE_MARGIN_M
    return box(min(xs) - m, min(ys) - m, max(xs) + m, max(ys) + m)


def build_geometry(mission: Mission, clearance_m: float) -> PlanGeometry:
    """Build the planner's map of a mission; PlanError names what makes planning impossible."""
    count = len(mission.obstacles) + len(mission.nogo)
    if count > MAX_PLAN_OBSTACLES:
        raise PlanError(
            "obstacles",
            "",
            f"{len(mission.obstacles)} known obstacles and {len(mission.nogo)} no-go areas: the "
            f"planner routes around at most {MAX_PLAN_OBSTACLES} (its visibility graph grows "
            "with the square of their corners); merge blocks of buildings into one polygon",
        )
    frame = LocalFrame(mission.origin.lat, mission.origin.lon)
    blockers: list[Blocker] = []
    sight: list[BaseGeometry] = []
    raws: list[BaseGeometry] = []
    for ob in mission.obstacles:
        xy = [frame.to_local(p.lat, p.lon) for p in ob.points]
        raw = LineString(xy).buffer(ob.width_m / 2.0) if ob.shape == "line" else Polygon(xy)
        blockers.append(Blocker(_label("obstacle", ob.id, ob.name), raw, grow(raw, clearance_m)))
        raws.append(raw)
        if ob.height_m >= SIGHT_BLOCK_HEIGHT_M and ob.kind not in _SEE_THROUGH:
            sight.append(raw)
    for area in mission.nogo:
        raw = Polygon([frame.to_local(p.lat, p.lon) for p in area.points])
        blockers.append(
            Blocker(_label("no-go area", area.id, area.name), raw, grow(raw, clearance_m))
        )
    raw_fence = _fence(mission, frame)
    fence = raw_fence.buffer(-clearance_m, join_style="mitre", mitre_limit=2.0)
    if not isinstance(fence, Polygon) or fence.is_empty:
        raise PlanError("geofence", "points", "too narrow for the robot and its clearance")
    blocked = shapely.union_all([b.grown for b in blockers]) if blockers else Polygon()
    free = fence.difference(blocked) if blockers else fence
    # Legs are tested against what they must not touch; between points inside a convex fence
    # a leg stays inside, so only the notches of a concave one join the blocked set.
    notches = fence.convex_hull.difference(fence)
    if notches.area > 1e-6:
        blocked = shapely.union_all([blocked, notches])
    if free.is_empty:
        raise PlanError("geofence", "points", "no free space is left inside it: obstacles cover it")
    survey_raw = raw_fence
    if mission.survey is not None and mission.survey.area is not None:
        area = Polygon([frame.to_local(p.lat, p.lon) for p in mission.survey.area])
        survey_raw = area.intersection(raw_fence)
        if survey_raw.area <= 0.0:
            raise PlanError("survey", "area", "lies wholly outside the geofence")
    for g in (free, blocked):
        shapely.prepare(g)
    sight_union = shapely.union_all(sight) if sight else None
    if sight_union is not None:
        shapely.prepare(sight_union)
    footprints = shapely.union_all(raws) if raws else None
    if footprints is not None:
        shapely.prepare(footprints)
    return PlanGeometry(
        frame,
        clearance_m,
        tuple(blockers),
        free,
        blocked,
        fence,
        survey_raw,
        sight_union,
        footprints,
    )
