"""The visibility graph of free space and the shortest obstacle-free legs between scan points.

Nodes are the reflex corners of free space (the convex corners of grown obstacles and the
inward corners of the shrunk geofence), nudged 5 cm into free space, plus the terminals (home,
end, candidate scan points). Shortest paths in a polygonal domain bend only at such corners,
and only where the path is tangent to the boundary there, so a corner-to-corner pair is tested
only when the segment leaves both corners' neighbours on one side (the reduced visibility
graph): in a village that drops about three in four pairs before any geometry is touched. The
pairs left are tested in one vectorised shapely call against the prepared free space.

Corners closer than the minimum spacing are merged into one (the first of each cluster): the
robot chases GPS noise between waypoints closer than a few sigmas (the qualifying 1 lesson).
Every edge is tested from the corners that remain, so merging never makes a leg unsafe; it can
only close a gap too tight for waypoints anyway.

Shortest paths: :func:`scipy.sparse.csgraph.dijkstra` from every terminal, on edge weights of
:func:`weed_core.mission.estimate.leg_time_s` (each waypoint is a stop, so a path's time is the
sum of its legs' times, exactly the mission estimate).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import shapely
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from weed_core.planner.errors import PlanCancelled, PlanError

F64 = npt.NDArray[np.float64]
I64 = npt.NDArray[np.int64]
NUDGE_M = 0.05  # corners move this far into free space so legs from them test cleanly
MAX_CORNERS = 6000  # the graph's pair count grows with the square of this
_CHUNK = 200_000  # segments per shapely call (bounds the temporary arrays)


@dataclass(frozen=True)
class VisibilityGraph:
    """Nodes (corners first, then terminals) and the visible, tangent edges between them.

    ``xy``: (M, 2) float64 metres; ``n_corners``: the first rows that are corners;
    ``edges``: (E, 2) int64 node pairs, i < j; ``length_m``: (E,) float64.
    """

    xy: F64
    n_corners: int
    edges: I64
    length_m: F64

    @property
    def terminals(self) -> range:
        """Node indices of the terminals, in the order they were given."""
        return range(self.n_corners, len(self.xy))


def _rings(free: BaseGeometry) -> list[F64]:
    """Return free space's rings, each (K, 2) without the closing point, free space on the left."""
    out = []
    parts = getattr(free, "geoms", [free])
    for part in parts:
        if not isinstance(part, Polygon) or part.is_empty:
            continue
        part = shapely.orient_polygons(part)  # exterior CCW, holes CW: free space on the left
        for ring in (part.exterior, *part.interiors):
            out.append(np.asarray(ring.coords)[:-1])
    return out


def reflex_corners(free: BaseGeometry) -> tuple[F64, F64, F64]:
    """Return free space's reflex corners (nudged inside), and each one's ring neighbours.

    A corner where the boundary turns right (free space on the left) is convex for the
    obstacle: paths bend there. Returns (corners, previous, next), each (K, 2).
    """
    corners, prevs, nexts = [], [], []
    for ring in _rings(free):
        prev, nxt = np.roll(ring, 1, axis=0), np.roll(ring, -1, axis=0)
        e1, e2 = ring - prev, nxt - ring
        cross = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
        keep = cross < -1e-9
        if not keep.any():
            continue
        n1 = np.column_stack([-e1[:, 1], e1[:, 0]]) / np.linalg.norm(e1, axis=1)[:, None]
        n2 = np.column_stack([-e2[:, 1], e2[:, 0]]) / np.linalg.norm(e2, axis=1)[:, None]
        d = n1 + n2
        d /= np.maximum(np.linalg.norm(d, axis=1), 1e-12)[:, None]
        corners.append((ring + NUDGE_M * d)[keep])
        prevs.append(prev[keep])
        nexts.append(nxt[keep])
    if not corners:
        empty = np.zeros((0, 2))
        return empty, empty, empty
    return np.concatenate(corners), np.concatenate(prevs), np.concatenate(nexts)


def merge_close(points: F64, spacing_m: float) -> I64:
    """Return the indices of points kept when those closer than ``spacing_m`` are merged.

    Clusters are the connected groups of pairs within the spacing; the first point of each
    cluster (in input order) stands for it.
    """
    if spacing_m <= 0.0 or len(points) < 2:
        return np.arange(len(points), dtype=np.int64)
    pairs = cKDTree(points).query_pairs(spacing_m, output_type="ndarray")
    parent = np.arange(len(points))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = int(parent[i])
        return i

    for a, b in pairs.tolist():
        ra, rb = find(a), find(b)
        if ra != rb:
            parent[max(ra, rb)] = min(ra, rb)
    roots = np.array([find(i) for i in range(len(points))])
    return np.flatnonzero(roots == np.arange(len(points))).astype(np.int64)


def segments_clear(blocked: BaseGeometry, a: F64, b: F64) -> npt.NDArray[np.bool_]:
    """Tell, for each segment a[k]-b[k] ((N, 2) arrays), whether it misses the blocked set.

    ``blocked`` should be prepared: GEOS then indexes its edges once, and a segment costs a
    few microseconds (``covers`` against free space was 3-5x slower here, an STRtree of the
    separate obstacles 6x).
    """
    out = np.zeros(len(a), dtype=bool)
    for s in range(0, len(a), _CHUNK):
        lines = shapely.linestrings(np.stack([a[s : s + _CHUNK], b[s : s + _CHUNK]], axis=1))
        out[s : s + _CHUNK] = ~shapely.intersects(blocked, lines)
    return out


def _tangent_pairs(xy: F64, nc: int, prevs: F64, nexts: F64) -> tuple[I64, I64]:
    """Return the pairs i < j whose segment is tangent at each end that is a corner.

    The line v->w is tangent at corner v when v's two ring neighbours lie on one side of it;
    computed for all pairs at once as (M, M) sign matrices.
    """
    m = len(xy)
    ok = np.ones((m, m), dtype=bool)
    if nc:
        v = xy[:nc]
        dx = xy[None, :, 0] - v[:, None, 0]  # (nc, M): w - v
        dy = xy[None, :, 1] - v[:, None, 1]
        p, n = prevs - v, nexts - v
        s1 = dx * p[:, 1, None] - dy * p[:, 0, None]
        s2 = dx * n[:, 1, None] - dy * n[:, 0, None]
        ok[:nc] = s1 * s2 >= 0.0
    ok &= ok.T
    i, j = np.nonzero(np.triu(ok, k=1))
    return i.astype(np.int64), j.astype(np.int64)


def build_visibility(
    free: BaseGeometry,
    blocked: BaseGeometry,
    terminals: F64,
    spacing_m: float,
    cancelled: Callable[[], bool] = lambda: False,
) -> VisibilityGraph:
    """Build the reduced visibility graph of free space with these terminals ((T, 2) metres).

    ``blocked`` is everything a leg must not touch (grown obstacles and no-go areas, and what
    lies outside the shrunk geofence), prepared; the terminals must lie in ``free``.
    """
    corners, prevs, nexts = reflex_corners(free)
    inside = shapely.contains_xy(free, corners[:, 0], corners[:, 1]) if len(corners) else []
    keep = np.flatnonzero(inside)
    corners, prevs, nexts = corners[keep], prevs[keep], nexts[keep]
    kept = merge_close(corners, spacing_m)
    corners, prevs, nexts = corners[kept], prevs[kept], nexts[kept]
    if len(corners) > MAX_CORNERS:
        raise PlanError(
            "obstacles",
            "points",
            f"the known obstacles have {len(corners)} corners after growing and merging, over "
            f"the planner's {MAX_CORNERS}: simplify their outlines or merge blocks of buildings",
        )
    nc = len(corners)
    xy = np.concatenate([corners, terminals]) if len(terminals) else corners
    i, j = _tangent_pairs(xy, nc, prevs, nexts)
    if cancelled():
        raise PlanCancelled("the visibility graph")
    clear = segments_clear(blocked, xy[i], xy[j])
    i, j = i[clear], j[clear]
    length = np.hypot(*(xy[j] - xy[i]).T)
    return VisibilityGraph(xy, nc, np.column_stack([i, j]).astype(np.int64), length)


def shortest_paths(
    graph: VisibilityGraph, leg_cost: Callable[[F64], F64]
) -> tuple[F64, npt.NDArray[np.int32]]:
    """Return terminal-to-terminal costs (T, T) and Dijkstra predecessors (T, M).

    ``leg_cost`` maps edge lengths (m) to their costs (s); unreachable pairs cost inf.
    """
    m = len(graph.xy)
    w = leg_cost(graph.length_m)
    w = np.maximum(w, 1e-9)  # csgraph treats an explicit 0 as no edge
    a, b = graph.edges[:, 0], graph.edges[:, 1]
    # both directions given: a directed search on the symmetric matrix skips csgraph's own
    # symmetrising copy
    rows, cols = np.concatenate([a, b]), np.concatenate([b, a])
    matrix = csr_matrix((np.concatenate([w, w]), (rows, cols)), shape=(m, m))
    sources = np.asarray(graph.terminals)
    dist, pred = dijkstra(matrix, directed=True, indices=sources, return_predecessors=True)
    return np.asarray(dist[:, sources]), np.asarray(pred, dtype=np.int32)


def path_nodes(graph: VisibilityGraph, pred: npt.NDArray[np.int32], s: int, t: int) -> list[int]:
    """Return the node indices of the shortest path from terminal s to terminal t (both ends)."""
    start, node = graph.n_corners + s, graph.n_corners + t
    out = [node]
    while node != start:
        node = int(pred[s, node])
        if node < 0:
            raise ValueError(f"terminal {t} is not reachable from terminal {s}")
        out.append(node)
    return out[::-1]
