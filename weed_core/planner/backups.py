"""Backups that really differ: detours around the primary's riskiest stretches.

A *stretch* is the primary's path between stops (home, scan points, the end), at least four
corridor half-widths long (:func:`weed_core.planner.routes.stretches`). Its risk adds three
terms: length (a long off-road stretch has more room for an unknown fence, 1 per 400 m),
narrowness (the tightest clearance to a known obstacle: 2 at 0 m, falling to 0 at 10 m) and
buildings along it (obstacles within 20 m, per 100 m, halved). The ``2k`` riskiest stretches
get a detour, and the ``k`` with the largest risk times the detour's share outside the
corridor become backups. A detour is the shortest obstacle-free path between the stretch's two
stops with the primary's corridor there (its path buffered by ``corridor_m``) added as an
obstacle (and every metre inside the rest of the primary's corridor costing
``1 + CORRIDOR_PENALTY``), except one corridor width at each end (flat-capped) so the detour
can leave and rejoin. A detour is searched in a region around the stretch first and in the
whole map if that fails; a stretch with no detour gets no backup (it is said in the result).

A backup route is its detour followed by the rest of the primary from where the detour rejoins
(so the scans after it are still made), with any later leg that would cross the same blocked
corridor routed round it too (a plan that goes out and comes back the same way would otherwise
meet the same fence on the way home), and backups are ordered along the primary. That is
what the simulator's switch expects (:mod:`weed_core.nav.executive`, docs/simulator.md): on a
progress timeout it joins the *next* route at its nearest waypoint whose straight path is clear
and that does not lie towards the goal that stalled; each backup starts on the route before it
(a stop of the primary, which the previous backup also passes), so the mission checks'
``backup_start`` and ``backup_end`` hold. A blockage on a later stretch while still on the
primary costs one extra timeout: the first backup retraces the primary there before the switch
to the backup made for it.

Three shares of length measure a backup (:func:`overlap_share`). ``corridor_share``: its
detour's share inside the whole primary's corridor (the primary path buffered by
``corridor_m``); one fence across a corridor blocks every path inside it, so a detour over
``MAX_OVERLAP`` is dropped (and said) rather than offered, and the ``k`` kept are ranked with it.
``detour_overlap`` (reported): the detour's share inside the corridor of the stretch it replaces,
the figure that says whether a fence there blocks the backup too; it is never 0, as the detour
leaves and rejoins at stops inside that corridor (at least ``2 * corridor_m`` of it).
DESIGN's ``overlap`` (reported, :mod:`weed_core.planner.plan`): the whole backup route's share
inside the primary's corridor; it is high by design, since after rejoining the backup *is* the
rest of the primary (the simulator only switches forward, to the next route, and a route's end
is the mission's end: no route hands back to another).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import shapely
from shapely.geometry import LineString, box
from shapely.geometry.base import BaseGeometry
from shapely.ops import substring
from shapely.strtree import STRtree

from weed_core.planner.errors import PlanCancelled
from weed_core.planner.geometry import PlanGeometry
from weed_core.planner.visibility import build_visibility, path_nodes, shortest_paths

F64 = npt.NDArray[np.float64]
NEAR_M = 20.0  # obstacles this close to a stretch count as "between buildings"
NARROW_M = 10.0  # clearance below which a stretch counts as a narrow gap
CORRIDOR_PENALTY = 4.0  # extra cost per metre of a detour inside the primary's corridor
MAX_OVERLAP = 0.75  # a detour sharing more of the corridor is no backup: one fence stops both


@dataclass(frozen=True)
class Stretch:
    """The primary's path between two stops: waypoint indices ``start``..``end``, ``xy`` (P, 2)."""

    start: int
    end: int
    xy: F64

    @property
    def length_m(self) -> float:
        """Length of the stretch, m."""
        return float(np.hypot(*np.diff(self.xy, axis=0).T).sum())


@dataclass(frozen=True)
class Backup:
    """A detour around one stretch: ``xy`` (Q, 2) from the stretch's start to its end, m."""

    stretch: Stretch
    xy: F64
    corridor_share: float  # of the detour, inside the whole primary's corridor
    detour_overlap: float  # of the detour, inside the replaced stretch's corridor
    risk: float
    reason: str
    block: BaseGeometry  # the corridor's middle the detour avoids, local m


def stretch_risk(stretch: Stretch, footprints: STRtree | None) -> tuple[float, str]:
    """Return a stretch's risk and its main reason (module docstring)."""
    line = LineString(stretch.xy)
    length = stretch.length_m
    terms = {"long stretch": length / 400.0, "narrow gap": 0.0, "between buildings": 0.0}
    if footprints is not None and length > 0:
        near = footprints.query(line, predicate="dwithin", distance=NEAR_M)
        if len(near):
            geoms = footprints.geometries.take(near)
            clearance = float(shapely.distance(line, geoms).min())
            terms["narrow gap"] = 2.0 * max(0.0, (NARROW_M - clearance) / NARROW_M)
            terms["between buildings"] = 0.5 * len(near) / max(1.0, length / 100.0)
    reason = max(terms, key=lambda k: terms[k])
    return sum(terms.values()), reason


def overlap_share(path: F64, corridor: BaseGeometry) -> float:
    """Return the share of a path's length inside a corridor polygon."""
    line = LineString(path)
    if line.length <= 0.0:
        return 1.0
    return float(line.intersection(corridor).length / line.length)


def _inside_share(graph_xy: F64, edges: npt.NDArray[np.int64], corridor: BaseGeometry) -> F64:
    """Return, per edge, the share of sample points (every ~10 m) inside the corridor."""
    a, b = graph_xy[edges[:, 0]], graph_xy[edges[:, 1]]
    n = np.maximum(2, np.ceil(np.hypot(*(b - a).T) / 10.0).astype(np.int64))
    owner = np.repeat(np.arange(len(edges)), n)
    t = (np.arange(owner.size) - np.repeat(np.cumsum(n) - n, n)) / np.repeat(n - 1, n)
    pts = a[owner] + (b - a)[owner] * t[:, None]
    inside = shapely.contains_xy(corridor, pts[:, 0], pts[:, 1]).astype(np.float64)
    return np.asarray(np.bincount(owner, weights=inside, minlength=len(edges)) / n)


def detour(
    geom: PlanGeometry,
    stretch: Stretch,
    corridor_m: float,
    spacing_m: float,
    region_m: float | None,
    corridor: BaseGeometry | None = None,
) -> F64 | None:
    """Return the shortest free path between a stretch's ends that avoids its corridor.

    With ``corridor`` (the whole primary's, prepared), a metre inside it costs
    ``1 + CORRIDOR_PENALTY``: the detour keeps out of the rest of the primary's corridor
    where it can, not only out of the stretch it replaces.
    """
    block = corridor_block(stretch, corridor_m)
    return around(geom, block, stretch.xy[0], stretch.xy[-1], spacing_m, region_m, corridor)


def corridor_block(stretch: Stretch, corridor_m: float) -> BaseGeometry:
    """Return the stretch's corridor less one corridor width at each end, flat-capped.

    The detour may leave along the primary for that width (a stop in a corner of the geofence
    has no other way out).
    """
    line = LineString(stretch.xy)
    cut = min(corridor_m + 1.0, line.length / 3.0)
    return substring(line, cut, line.length - cut).buffer(corridor_m, cap_style="flat")


def around(
    geom: PlanGeometry,
    block: BaseGeometry,
    a: F64,
    b: F64,
    spacing_m: float,
    region_m: float | None,
    corridor: BaseGeometry | None = None,
) -> F64 | None:
    """Return the shortest free path from a to b that keeps out of ``block``, or None."""
    free = geom.free.difference(block)
    if region_m is not None:
        x0, y0 = np.minimum(a, b) - region_m
        x1, y1 = np.maximum(a, b) + region_m
        free = free.intersection(box(x0, y0, x1, y1))
    blocked = shapely.union_all([geom.blocked, block])
    shapely.prepare(free)
    shapely.prepare(blocked)
    if not (shapely.contains_xy(free, *a) and shapely.contains_xy(free, *b)):
        return None
    graph = build_visibility(free, blocked, np.array([a, b]), spacing_m)
    weight = graph.length_m
    if corridor is not None and len(graph.edges):
        weight = weight * (1.0 + CORRIDOR_PENALTY * _inside_share(graph.xy, graph.edges, corridor))
    cost, pred = shortest_paths(graph, lambda _length: weight)
    if not np.isfinite(cost[0, 1]):
        return None
    return graph.xy[path_nodes(graph, pred, 0, 1)]


def plan_backups(
    geom: PlanGeometry,
    stretches: list[Stretch],
    primary_xy: F64,
    count: int,
    corridor_m: float,
    spacing_m: float,
    cancelled: Callable[[], bool] = lambda: False,
) -> tuple[list[Backup], list[str]]:
    """Return detours for the ``count`` riskiest stretches (ordered along the primary), and
    notes on the stretches that had none."""
    if count <= 0 or len(primary_xy) < 2:
        return [], []
    raws = [b.raw for b in geom.blockers]
    tree = STRtree(raws) if raws else None
    corridor = LineString(primary_xy).buffer(corridor_m)
    shapely.prepare(corridor)
    # A stretch shorter than the two end discs has no corridor left to avoid.
    scored = [(*stretch_risk(s, tree), s) for s in stretches if s.length_m > 3.0 * corridor_m]
    scored.sort(key=lambda t: -t[0])
    out: list[Backup] = []
    notes: list[str] = []
    # Detours are tried for twice as many stretches as wanted and the best kept by risk times
    # the share outside the corridor: a backup for a risky stretch that shares the primary's
    # corridor anyway protects less than one for a slightly less risky stretch that does not.
    for risk, reason, s in scored:
        if len(out) >= 2 * count:
            break
        if cancelled():
            raise PlanCancelled("backups")
        local = max(3.0 * corridor_m, 0.5 * s.length_m, 150.0)
        path = detour(geom, s, corridor_m, spacing_m, local, corridor)
        if path is None:
            path = detour(geom, s, corridor_m, spacing_m, None, corridor)
        if path is None:
            notes.append(
                f"no detour outside the {corridor_m:.0f} m corridor of the stretch to waypoint "
                f"{s.end} ({reason}): it has no backup"
            )
            continue
        share = overlap_share(path, corridor)
        if share > MAX_OVERLAP:
            notes.append(
                f"the detour of the stretch to waypoint {s.end} ({reason}) runs "
                f"{100 * share:.0f}% inside the primary's corridor: no backup made for it"
            )
            continue
        own = LineString(s.xy).buffer(corridor_m)
        block = corridor_block(s, corridor_m)
        out.append(Backup(s, path, share, overlap_share(path, own), risk, reason, block))
    out.sort(key=lambda bk: -bk.risk * (1.0 - bk.corridor_share))
    out = sorted(out[:count], key=lambda bk: bk.stretch.start)
    return out, notes
