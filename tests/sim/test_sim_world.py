"""World geometry and sonar ray casting against shapely as the reference."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Point
from simkit import FRAME, box, line, mission, poly, route

from weed_core.robot.config import SonarConfig
from weed_core.sensors import Noise, SonarRing
from weed_core.world import EdgeCache, GeoApprox, WorldModel, build_world, cast_rays, raycast


def _world() -> WorldModel:
    m = mission(
        [route("p", [(0, 0), (50, 0)])],
        obstacles=[box("house", 10, 2, 20, 12, kind="building", height_m=5)],
        world={
            "obstacles": [line("fence", [(30, -10), (30, 10)], kind="fence", width_m=0.2)],
            "hazards": [poly("bank", [(40, -5), (45, -5), (45, 5), (40, 5)])],
        },
        geofence={
            "points": [
                {"lat": 51.17, "lon": -2.05},
                {"lat": 51.19, "lon": -2.05},
                {"lat": 51.19, "lon": -2.01},
                {"lat": 51.17, "lon": -2.01},
            ]
        },
    )
    return build_world(m, FRAME)


def test_world_holds_known_and_unknown_obstacles_with_line_width() -> None:
    w = _world()
    assert w.obstacle_ids == ["house", "fence"]
    assert w.obstacle_known == [True, False]
    fence = w.obstacles[1]
    assert math.isclose(fence.area, 20 * 0.2, rel_tol=1e-3)
    assert w.hazard_at(42, 0) == ("bank", "steep_bank")
    assert w.hazard_at(38, 0) is None
    assert w.inside_geofence(0, 0)
    assert not w.inside_geofence(5000, 0)
    # the house blocks sight, the fence does not; the planner knows only the house
    assert not w.line_of_sight(15, 0, 15, 20)
    assert w.line_of_sight(25, 0, 35, 0)
    assert not w.known_path_clear(15, 0, 15, 20)
    assert w.known_path_clear(25, 0, 35, 0)


@settings(max_examples=60, deadline=None)
@given(x=st.floats(-5, 45), y=st.floats(-15, 20), a=st.floats(-math.pi, math.pi))
def test_ray_cast_matches_shapely(x: float, y: float, a: float) -> None:
    w = _world()
    geoms = shapely.unary_union(w.obstacles)
    if geoms.contains(Point(x, y)):
        return
    cache = EdgeCache(w.ex1, w.ey1, w.ex2, w.ey2, radius_m=10.0, refresh_m=3.0)
    cache.update(x, y)
    got = cast_rays(cache, x, y, [math.cos(a)], [math.sin(a)], 6.0)
    ray = LineString([(x, y), (x + 6 * math.cos(a), y + 6 * math.sin(a))])
    hit = ray.intersection(geoms.boundary)
    want = None if hit.is_empty else Point(x, y).distance(hit)
    if want is None:
        assert got is None
    else:
        assert got is not None and abs(got - want) < 1e-6
    # the exact clearance and its cheap lower bound
    d = geoms.boundary.distance(Point(x, y))
    if d < 10.0:
        assert abs(cache.distance(x, y) - d) < 1e-6
    assert cache.clearance_bound(x + 1.0, y) <= geoms.boundary.distance(Point(x + 1.0, y)) + 1e-9


def test_cache_refreshes_only_after_moving() -> None:
    w = _world()
    cache = EdgeCache(w.ex1, w.ey1, w.ex2, w.ey2, radius_m=10.0, refresh_m=3.0)
    cache.update(0, 0)
    cache.update(2.0, 0)
    assert cache.refreshes == 1
    cache.update(3.5, 0)
    assert cache.refreshes == 2
    cache.update(500, 500)
    assert cache.count == 0 and cast_rays(cache, 500, 500, [1.0], [0.0], 6.0) is None


def test_sonar_ring_fires_in_turn_takes_the_nearest_ray_and_clamps() -> None:
    w = _world()
    cache = EdgeCache(w.ex1, w.ey1, w.ex2, w.ey2, radius_m=10.0, refresh_m=3.0)
    cfg = SonarConfig(noise_sigma_m=0.0)
    ring = SonarRing(cfg, Noise(0, enabled=False))
    cache.update(27.0, 0.0)
    t, out = 0.0, []
    while len(out) < 6:
        if ring.due(t):
            out.append(ring.fire(cache, 27.0, 0.0, 0.0))
        t += 0.02
    assert [o[0] for o in out] == [0, 1, 2, 3, 4, 5]
    assert math.isclose(t, 6 * 0.065, abs_tol=0.03)  # a full ring takes about 0.39 s
    front = out[0][2]
    # fence face at x = 29.9, sensor on the rim at x = 27.2
    assert front is not None and math.isclose(front, 29.9 - 27.2, abs_tol=1e-6)
    assert out[3][2] is None  # nothing behind within 6 m
    cache.update(29.75, 0.0)
    ring.next_index = 0
    _, _, near = ring.fire(cache, 29.75 - 0.2 + 0.1, 0.0, 0.0)
    assert near == cfg.min_range_m


def test_geo_approx_matches_pyproj() -> None:
    g = GeoApprox(FRAME, 3000.0)
    rng = np.random.default_rng(0)
    for x, y in rng.uniform(-3000, 3000, size=(50, 2)):
        lat, lon = g.to_geodetic(float(x), float(y))
        rx, ry = FRAME.to_local(lat, lon)
        assert math.hypot(rx - x, ry - y) < 1e-3


def test_geo_approx_has_the_bits_of_the_sum_over_its_terms() -> None:
    # to_geodetic spells the cubic out; it must add the terms in _terms' order, as a loop would
    g = GeoApprox(FRAME, 3000.0)
    powers = [(i, j) for i in range(4) for j in range(4 - i)]
    rng = np.random.default_rng(1)
    for x, y in rng.uniform(-3000, 3000, size=(2000, 2)):
        u, v = float(x) / g.scale_m, float(y) / g.scale_m
        lat, lon = FRAME.origin_lat, FRAME.origin_lon
        pu, pv = [1.0, u, u * u, u * u * u], [1.0, v, v * v, v * v * v]
        for (i, j), a, b in zip(powers, g._clat, g._clon, strict=True):
            lat += a * (pu[i] * pv[j])
            lon += b * (pu[i] * pv[j])
        assert g.to_geodetic(float(x), float(y)) == (lat, lon)


_coord = st.floats(-20.0, 20.0, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(_coord, _coord, _coord, _coord), min_size=7, max_size=64), _coord, _coord)
def test_clearance_of_a_few_dozen_edges_has_the_bits_of_the_numpy_formula(
    edges: list[tuple[float, float, float, float]], x: float, y: float
) -> None:
    # Up to 64 cached edges the distance is a scalar loop (faster compiled); it must give
    # numpy's result to the last bit, so a run does not depend on which path measured it.
    a = np.array(edges, dtype=np.float64).reshape(-1, 4)
    cache = EdgeCache(a[:, 0], a[:, 1], a[:, 2], a[:, 3], radius_m=1e6, refresh_m=1.0)
    cache.update(0.0, 0.0)
    assert cache.count == len(edges)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(raycast, "_SCALAR_EDGES", 0)  # numpy's path, as plain Python runs above 6
        want = cache.distance(x, y)
        mp.setattr(raycast, "_SCALAR_EDGES", 64)  # the scalar loop, as the compiled build runs
        assert cache.distance(x, y) == want
    assert raycast._numpy_formula_scalar(cache.py, x, y) == want
    assert cache.distance(x, y) == want  # whichever path this build takes


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.tuples(_coord, _coord, _coord, _coord), min_size=7, max_size=64),
    _coord,
    _coord,
    st.floats(-math.pi, math.pi, allow_nan=False),
)
def test_ray_fan_over_a_few_dozen_edges_hits_where_the_numpy_formula_does(
    edges: list[tuple[float, float, float, float]], ox: float, oy: float, heading: float
) -> None:
    a = np.array(edges, dtype=np.float64).reshape(-1, 4)
    cache = EdgeCache(a[:, 0], a[:, 1], a[:, 2], a[:, 3], radius_m=1e6, refresh_m=1.0)
    cache.update(0.0, 0.0)
    offs = [-0.4, -0.2, 0.0, 0.2, 0.4]
    cos_d = [math.cos(heading + o) for o in offs]
    sin_d = [math.sin(heading + o) for o in offs]
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(raycast, "_SCALAR_EDGES", 0)  # numpy's path
        want = cast_rays(cache, ox, oy, cos_d, sin_d, 1e6)
        mp.setattr(raycast, "_SCALAR_EDGES", 64)  # the scalar loop, as the compiled build runs
        got = cast_rays(cache, ox, oy, cos_d, sin_d, 1e6)
    assert got == want
