"""World randomization of campaign runs: random unknown obstacles and the known map's error."""

from __future__ import annotations

import math

import numpy as np
import pytest
from shapely.geometry import Point, Polygon
from simkit import FRAME, box, mission, poly, route

from weed_core.campaign import CampaignSpec, parse_vary, prepare_run
from weed_core.campaign.world import START_CLEAR_M, add_unknown_obstacles
from weed_core.world.model import build_world

FENCE = [(-40, -40), (120, -40), (120, 40), (-40, 40)]


def _fenced(**kw: object) -> object:
    return mission(
        [route("p", [(0, 0), (100, 0)])],
        geofence={"points": poly("g", FENCE)["points"]},
        obstacles=[box("shed", 50, 10, 60, 20, kind="building", height_m=3)],
        **kw,
    )


def _local(ob: object) -> Polygon:
    return Polygon([FRAME.to_local(p.lat, p.lon) for p in ob.points])  # type: ignore[attr-defined]


def test_random_obstacles_stay_inside_the_fence_off_the_start_and_apart() -> None:
    m = _fenced()
    spec = CampaignSpec(runs=20, seed=5, vary=(parse_vary("world.unknown_obstacles=25"),))
    kinds: set[str] = set()
    fence = Polygon(FENCE)
    shed = Polygon([(50, 10), (60, 10), (60, 20), (50, 20)])
    for i in range(0, 20, 4):
        p = prepare_run(m, spec, i)  # type: ignore[arg-type]
        obs = p.mission.world.obstacles
        assert p.unknown_placed == len(obs) == 25
        polys = [_local(o) for o in obs]
        for a, o in zip(polys, obs, strict=True):
            kinds.add(o.kind)
            assert fence.contains(a)
            assert a.distance(Point(0, 0)) >= START_CLEAR_M - 1.0
            assert a.distance(shed) >= 0.9
            w = max(a.bounds[2] - a.bounds[0], a.bounds[3] - a.bounds[1])
            low, high = {"tree": (0.25, 0.95), "rock": (0.3, 1.6), "vehicle": (1.6, 5.2)}[o.kind]
            assert low <= w <= high, (o.kind, w)
        for j, a in enumerate(polys):
            assert all(a.distance(b) >= 0.9 for b in polys[j + 1 :])
        build_world(p.mission)  # the simulator takes them
    assert kinds == {"tree", "rock", "vehicle"}


def test_without_a_geofence_obstacles_fall_in_the_missions_bounding_area() -> None:
    m = mission([route("p", [(0, 0), (100, 0), (100, 60)])])
    drawn = add_unknown_obstacles(m, 15, np.random.default_rng(1))
    xs = [x for o in drawn.mission.world.obstacles for x in _local(o).exterior.xy[0]]
    ys = [y for o in drawn.mission.world.obstacles for y in _local(o).exterior.xy[1]]
    assert drawn.unknown_placed == 15
    assert min(xs) >= -20.5 and max(xs) <= 120.5 and min(ys) >= -20.5 and max(ys) <= 80.5


def test_a_count_that_does_not_fit_places_what_fits() -> None:
    tiny = [(-12, -12), (12, -12), (12, 12), (-12, 12)]
    m = mission([route("p", [(0, 0), (10, 0)])], geofence={"points": poly("g", tiny)["points"]})
    drawn = add_unknown_obstacles(m, 200, np.random.default_rng(2))
    assert 0 < drawn.unknown_placed < 200
    assert len(drawn.mission.world.obstacles) == drawn.unknown_placed


def test_jitter_moves_the_real_obstacles_and_keeps_the_map_for_the_planner() -> None:
    obstacles = [box(f"b{k}", 10 * k, 30, 10 * k + 2, 32) for k in range(300)]
    m = mission([route("p", [(0, 0), (30, 0)])], obstacles=obstacles)
    spec = CampaignSpec(runs=1, seed=3, vary=(parse_vary("world.obstacle_jitter_m=2"),))
    p = prepare_run(m, spec, 0)
    assert p.mission.obstacles == ()
    assert [n.id for n in p.mission.nogo] == [f"b{k}.mapped" for k in range(300)]
    moved = {o.id: _local(o) for o in p.mission.world.obstacles}
    offsets = []
    for k in range(300):
        mapped = _local(p.mission.nogo[k])
        dx = moved[f"b{k}"].centroid.x - mapped.centroid.x
        dy = moved[f"b{k}"].centroid.y - mapped.centroid.y
        assert mapped.area == pytest.approx(4.0, rel=0.02)
        offsets += [dx, dy]
    assert np.std(offsets) == pytest.approx(2.0, rel=0.15)
    assert abs(np.mean(offsets)) < 0.4
    w = build_world(p.mission)
    assert not any(w.obstacle_known)  # the real obstacles are unknown to the planner
    assert not w.known_path_clear(11, 20, 11, 40)  # but the planner still avoids the mapped ones


def test_prepared_runs_are_the_same_for_the_same_seed_and_index() -> None:
    m = _fenced()
    vary = (parse_vary("world.unknown_obstacles=2:6"), parse_vary("world.obstacle_jitter_m=1"))
    spec = CampaignSpec(runs=4, seed=11, vary=vary)
    a = [prepare_run(m, spec, i) for i in range(4)]  # type: ignore[arg-type]
    b = [prepare_run(m, spec, i) for i in range(4)]  # type: ignore[arg-type]
    assert [x.mission for x in a] == [x.mission for x in b]
    assert len({x.mission.model_dump_json() for x in a}) == 4
    assert [x.seed for x in a] == [11, 12, 13, 14]
    assert math.isclose(a[0].config.gps.sigma_m, b[0].config.gps.sigma_m)


def test_footprints_equal_the_worlds_own_obstacle_polygons() -> None:
    from weed_core.campaign.world import footprints
    from weed_core.world.model import obstacle_polygon

    obs = [
        box("a", 0, 0, 4, 3),
        poly("ell", [(10, 0), (16, 0), (16, 2), (12, 2), (12, 6), (10, 6)]),
        {"id": "fence", "shape": "line", "width_m": 0.4,
         "points": poly("y", [(20, 0), (30, 5), (40, 0)])["points"]},
        box("b", 50, 0, 52, 9),
    ]  # fmt: skip
    m = mission([route("p", [(0, 0), (30, 0)])], world={"obstacles": obs})
    fast = footprints(FRAME, m.world.obstacles)
    slow = [obstacle_polygon(FRAME, o) for o in m.world.obstacles]
    assert [g.geom_type for g in slow] == ["Polygon"] * 4
    for f, s in zip(fast, slow, strict=True):
        assert f.symmetric_difference(s).area < 1e-6 * max(s.area, 1.0)
