"""The simulator's world in the local ENU frame, built once from a Mission.

Obstacles are what the robot can hit and the sonar can hear: the planner's known obstacles
(``mission.obstacles``) plus the world's unknown ones (``mission.world.obstacles``, e.g. the
finale's fence). A line obstacle becomes a polygon of its width. Hazards (a steep bank) are
ground the sonar cannot see; entering one disables the robot. Tall opaque obstacles block the
camera's line of sight.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt
import shapely
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.strtree import STRtree

from weed_core.geo import LocalFrame
from weed_core.mission.model import LatLon, Mission, Obstacle

F64 = npt.NDArray[np.float64]

# Chain-link fences and foliage let the camera see through; everything else at least as tall as
# the camera's line of sight (about 1 m here) blocks it.
_SEE_THROUGH = frozenset({"fence", "vegetation"})
SIGHT_BLOCK_HEIGHT_M = 1.0


@dataclass(frozen=True)
class Target:
    """A target in the local frame."""

    id: str
    kind: str
    x_m: float
    y_m: float
    size_m: float
    height_m: float


@dataclass
class WorldModel:
    """Geometry of one run. Edge arrays have shape (E,), metres, local ENU.

    Attributes
    ----------
    obstacles : list of shapely polygons (known first, then unknown)
    obstacle_ids, obstacle_known : per obstacle
    ex1, ey1, ex2, ey2 : (E,) float64, every obstacle boundary segment
    hazards : list of (id, kind, bbox, polygon)
    targets : list of Target
    geofence : polygon or None
    """

    frame: LocalFrame
    obstacles: list[Polygon]
    obstacle_ids: list[str]
    obstacle_known: list[bool]
    ex1: F64
    ey1: F64
    ex2: F64
    ey2: F64
    hazards: list[tuple[str, str, tuple[float, float, float, float], Polygon]]
    targets: list[Target]
    geofence: Polygon | None
    sight_tree: STRtree | None
    known_tree: STRtree | None
    extent_m: float
    _sight_geoms: list[BaseGeometry] = field(default_factory=list)
    _known_geoms: list[BaseGeometry] = field(default_factory=list)

    def hazard_at(self, x_m: float, y_m: float) -> tuple[str, str] | None:
        """Return (id, kind) of the hazard containing the point, or None."""
        for hid, kind, (x0, y0, x1, y1), poly in self.hazards:
            if x0 <= x_m <= x1 and y0 <= y_m <= y1 and shapely.contains_xy(poly, x_m, y_m):
                return hid, kind
        return None

    def inside_geofence(self, x_m: float, y_m: float) -> bool:
        """Whether the point is inside the geofence (True when there is none)."""
        if self.geofence is None:
            return True
        return bool(shapely.contains_xy(self.geofence, x_m, y_m))

    def line_of_sight(self, x0: float, y0: float, x1: float, y1: float) -> bool:
        """Whether nothing opaque and tall stands between two points."""
        if self.sight_tree is None:
            return True
        hits = self.sight_tree.query(LineString([(x0, y0), (x1, y1)]), predicate="intersects")
        return len(hits) == 0

    def known_path_clear(self, x0: float, y0: float, x1: float, y1: float) -> bool:
        """Whether a straight path crosses no obstacle or no-go area the planner knows of."""
        if self.known_tree is None:
            return True
        hits = self.known_tree.query(LineString([(x0, y0), (x1, y1)]), predicate="intersects")
        return len(hits) == 0


class GeofenceWatch:
    """Answer :meth:`WorldModel.inside_geofence` for a moving point, mostly without GEOS.

    Around a point found inside, the open disk that reaches to the fence's boundary (less a
    millimetre for rounding) lies inside too, so a later point in that disk needs no polygon
    test. The robot moves about a metre between checks and is usually tens of metres from the
    fence, while one GEOS call cost 10-500 us inside the run (against 2 us alone). The answers
    are the polygon test's.
    """

    __slots__ = ("_cx", "_cy", "_r2", "_world")

    def __init__(self, world: WorldModel) -> None:
        self._world = world
        self._cx = self._cy = 0.0
        self._r2 = math.inf if world.geofence is None else -1.0

    def inside(self, x_m: float, y_m: float) -> bool:
        """Whether the point is inside the geofence (True when there is none)."""
        dx, dy = x_m - self._cx, y_m - self._cy
        if dx * dx + dy * dy < self._r2:
            return True
        fence = self._world.geofence
        inside = self._world.inside_geofence(x_m, y_m)
        if inside and fence is not None:
            r = float(fence.boundary.distance(Point(x_m, y_m))) - 1e-3
            self._cx, self._cy, self._r2 = x_m, y_m, (r * r if r > 0.0 else -1.0)
        return inside


def _ring_xy(frame: LocalFrame, points: tuple[LatLon, ...]) -> list[tuple[float, float]]:
    lat = np.array([p.lat for p in points])
    lon = np.array([p.lon for p in points])
    x, y = frame.to_local_array(lat, lon)
    return list(zip(x.tolist(), y.tolist(), strict=True))


def obstacle_polygon(frame: LocalFrame, ob: Obstacle) -> Polygon:
    """Return an obstacle as a polygon in the local frame (lines buffered by half their width)."""
    xy = _ring_xy(frame, ob.points)
    if ob.shape == "line":
        geom = LineString(xy).buffer(ob.width_m / 2.0, cap_style="flat", join_style="mitre")
    else:
        geom = Polygon(xy)
        if not geom.is_valid:
            geom = geom.buffer(0)
    if geom.geom_type == "MultiPolygon":
        geom = max(geom.geoms, key=lambda g: g.area)
    return geom  # type: ignore[no-any-return]


def _edges(polys: list[Polygon]) -> tuple[F64, F64, F64, F64]:
    xs1: list[float] = []
    ys1: list[float] = []
    xs2: list[float] = []
    ys2: list[float] = []
    for poly in polys:
        for ring in [poly.exterior, *poly.interiors]:
            c = list(ring.coords)
            for (ax, ay), (bx, by) in itertools.pairwise(c):
                xs1.append(ax)
                ys1.append(ay)
                xs2.append(bx)
                ys2.append(by)
    return np.array(xs1), np.array(ys1), np.array(xs2), np.array(ys2)


def build_world(mission: Mission, frame: LocalFrame | None = None) -> WorldModel:
    """Build the run's geometry from a mission."""
    frame = frame or LocalFrame(mission.origin.lat, mission.origin.lon)
    obs = [(o, True) for o in mission.obstacles] + [(o, False) for o in mission.world.obstacles]
    polys = [obstacle_polygon(frame, o) for o, _ in obs]
    ex1, ey1, ex2, ey2 = _edges(polys)
    sight = [
        p
        for p, (o, _) in zip(polys, obs, strict=True)
        if o.kind not in _SEE_THROUGH and o.height_m >= SIGHT_BLOCK_HEIGHT_M
    ]
    known = [p for p, (_, k) in zip(polys, obs, strict=True) if k]
    known += [Polygon(_ring_xy(frame, n.points)).buffer(0) for n in mission.nogo]
    hazards = []
    for h in mission.world.hazards:
        poly = Polygon(_ring_xy(frame, h.points)).buffer(0)
        shapely.prepare(poly)
        hazards.append((h.id, h.kind, tuple(poly.bounds), poly))
    targets = []
    for t in mission.world.targets:
        tx, ty = frame.to_local(t.lat, t.lon)
        targets.append(Target(t.id, t.kind, tx, ty, t.size_m, t.height_m))
    fence = None
    if mission.geofence is not None:
        fence = Polygon(_ring_xy(frame, mission.geofence.points)).buffer(0)
        shapely.prepare(fence)
    pts = [frame.to_local(w.lat, w.lon) for r in mission.routes for w in r.waypoints]
    extent = max(
        [abs(c) for p in pts for c in p]
        + [float(np.max(np.abs(np.concatenate([ex1, ey1])), initial=0.0))]
    )
    return WorldModel(
        frame=frame,
        obstacles=polys,
        obstacle_ids=[o.id for o, _ in obs],
        obstacle_known=[k for _, k in obs],
        ex1=ex1,
        ey1=ey1,
        ex2=ex2,
        ey2=ey2,
        hazards=hazards,  # type: ignore[arg-type]
        targets=targets,
        geofence=fence,
        sight_tree=STRtree(sight) if sight else None,
        known_tree=STRtree(known) if known else None,
        extent_m=extent + 200.0,
        _sight_geoms=sight,
        _known_geoms=known,
    )
