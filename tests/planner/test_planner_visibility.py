"""The visibility graph: every edge clear by brute force, shortest paths as the full graph's."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from planner_maps import mission
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from shapely.geometry import LineString

from weed_core.planner.geometry import build_geometry
from weed_core.planner.visibility import (
    build_visibility,
    merge_close,
    path_nodes,
    reflex_corners,
    shortest_paths,
)

BUILDINGS = [(40, 40, 20, 12), (90, 60, 16, 30), (60, 110, 40, 10), (140, 120, 12, 12)]
TERMINALS = np.array([[0.0, 0.0], [170.0, 160.0], [100.0, 20.0], [20.0, 160.0]])


def _geometry():  # type: ignore[no-untyped-def]
    return build_geometry(mission(BUILDINGS, fence=(100, 100, 240, 240)), 1.3)


def test_every_edge_is_clear_of_every_grown_building_checked_one_by_one() -> None:
    geom = _geometry()
    graph = build_visibility(geom.free, geom.blocked, TERMINALS, spacing_m=0.0)
    grown = [b.grown for b in geom.blockers]
    for i, j in graph.edges.tolist():
        leg = LineString([graph.xy[i], graph.xy[j]])
        assert not any(leg.intersects(g) for g in grown), (i, j)
        assert geom.fence.covers(leg)


def test_reduced_graph_gives_the_full_visibility_graphs_shortest_paths() -> None:
    geom = _geometry()
    graph = build_visibility(geom.free, geom.blocked, TERMINALS, spacing_m=0.0)
    cost, _ = shortest_paths(graph, lambda length: length)
    # Brute force: every pair of nodes, each segment tested alone against each building.
    grown = [b.grown for b in geom.blockers]
    rows, cols, w = [], [], []
    for i, j in itertools.combinations(range(len(graph.xy)), 2):
        leg = LineString([graph.xy[i], graph.xy[j]])
        if geom.fence.covers(leg) and not any(leg.intersects(g) for g in grown):
            rows += [i, j]
            cols += [j, i]
            w += [leg.length] * 2
    m = len(graph.xy)
    full = dijkstra(csr_matrix((w, (rows, cols)), shape=(m, m)), indices=list(graph.terminals))
    expected = full[:, list(graph.terminals)]
    assert np.isfinite(expected).all()
    np.testing.assert_allclose(cost, expected, rtol=1e-9)
    # and the reduced graph really is smaller than the full one
    assert len(graph.edges) < len(rows) // 2


def test_path_goes_round_a_building_between_two_points() -> None:
    geom = build_geometry(mission([(50, 0, 20, 40)], fence=(50, 0, 200, 200)), 1.3)
    graph = build_visibility(geom.free, geom.blocked, np.array([[20.0, 0.0], [80.0, 0.0]]), 0.0)
    cost, pred = shortest_paths(graph, lambda length: length)
    nodes = path_nodes(graph, pred, 0, 1)
    assert len(nodes) == 4  # start, two corners of the grown house, end
    assert cost[0, 1] > 60.0  # longer than the straight line through the house
    # up to a grown corner (38.7, 21.3), along the grown top side, down to the end
    around = 2 * np.hypot(38.7 - 20, 21.3) + (61.3 - 38.7)
    assert cost[0, 1] == pytest.approx(around, abs=0.3)


def test_corners_closer_than_the_spacing_are_merged() -> None:
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [1.5, 0.5], [10.0, 0.0], [30.0, 0.0], [30.0, 2.0]])
    kept = merge_close(pts, 2.0)
    assert kept.tolist() == [0, 3, 4]  # a chain of close points is one cluster
    assert merge_close(pts, 0.0).tolist() == list(range(6))


def test_two_houses_a_metre_apart_share_merged_corners() -> None:
    # Facing corners of the grown houses are ~1 m apart: with a 6 m spacing they merge.
    geom = build_geometry(mission([(0, 50, 20, 20), (23.6, 50, 20, 20)]), 1.3)
    corners, _, _ = reflex_corners(geom.free)
    merged = build_visibility(geom.free, geom.blocked, np.zeros((0, 2)), spacing_m=6.0)
    assert len(corners) == 8  # four per grown house (the fence's corners are no bends)
    assert merged.n_corners == 6  # the two facing pairs became one corner each
    for a, b in itertools.combinations(merged.xy[: merged.n_corners], 2):
        assert np.hypot(*(a - b)) >= 6.0
