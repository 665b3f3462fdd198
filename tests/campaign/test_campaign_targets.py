"""Random targets of a campaign (``world.random_targets``): where they fall, what they measure."""

from __future__ import annotations

import math

import numpy as np
import pytest
from shapely.geometry import Point, Polygon
from simkit import FRAME, box, mission, poly, route

from weed_core.campaign import CampaignSpec, check_vary, parse_vary, prepare_run, summarize
from weed_core.campaign.run import RunRow, simulate_prepared
from weed_core.campaign.targets import add_random_targets
from weed_core.world.model import build_world

FENCE = [(-100, -100), (300, -100), (300, 100), (-100, 100)]
AREA_A = [(0, 0), (40, 0), (40, 40), (0, 40)]  # 1600 m2
AREA_B = [(100, 0), (120, 0), (120, 40), (100, 40)]  # 800 m2: half A's size, three times its value
BUILDINGS = [box(f"house{k}", 5 + 12 * k, 5, 11 + 12 * k, 35, kind="building") for k in range(3)]


def _mission(**kw: object) -> object:
    base: dict[str, object] = {
        "geofence": {"points": poly("g", FENCE)["points"]},
        "obstacles": BUILDINGS,
        "interest_areas": [
            {"id": "a", "points": poly("a", AREA_A)["points"], "value": 1},
            {"id": "b", "points": poly("b", AREA_B)["points"], "value": 3},
        ],
        "survey": {"target_class": "ied"},
    }
    base.update(kw)
    return mission([route("p", [(0, -20), (150, -20)])], **base)


def _xy(targets: object) -> np.ndarray:
    return np.array([FRAME.to_local(t.lat, t.lon) for t in targets])  # type: ignore[attr-defined]


def _spec(text: str, runs: int = 4, seed: int = 0) -> CampaignSpec:
    return CampaignSpec(runs=runs, seed=seed, vary=(parse_vary(text),))


def test_the_same_seed_draws_the_same_targets_and_another_run_others() -> None:
    m = _mission()
    spec = _spec("world.random_targets=20", seed=7)
    a, b = prepare_run(m, spec, 1), prepare_run(m, spec, 1)  # type: ignore[arg-type]
    assert a.mission.world.targets == b.mission.world.targets
    assert len(a.random_targets) == 20
    other = prepare_run(m, spec, 2)  # type: ignore[arg-type]
    assert not np.allclose(_xy(a.mission.world.targets), _xy(other.mission.world.targets))


def test_adding_targets_leaves_the_unknown_obstacles_draws_alone() -> None:
    m = _mission(interest_areas=[], survey=None)
    obstacles = _spec("world.unknown_obstacles=5", seed=3)
    both = CampaignSpec(
        runs=4, seed=3, vary=(*obstacles.vary, parse_vary("world.random_targets=1"))
    )
    alone = prepare_run(m, obstacles, 0).mission.world.obstacles  # type: ignore[arg-type]
    together = prepare_run(m, both, 0)  # type: ignore[arg-type]
    assert len(together.random_targets) == 1
    # The single target might take an obstacle's spot; with 5 in 80,000 m2 it does not.
    assert together.mission.world.obstacles == alone


def test_targets_are_never_inside_or_touching_an_obstacle() -> None:
    m = _mission(interest_areas=[{"id": "a", "points": poly("a", AREA_A)["points"], "value": 1}])
    drawn, ids = add_random_targets(m, 400, np.random.default_rng(11))  # type: ignore[arg-type]
    houses = [Polygon([FRAME.to_local(p.lat, p.lon) for p in o.points]) for o in drawn.obstacles]
    targets = drawn.world.targets
    assert len(ids) == len(targets) == 400
    area = Polygon(AREA_A)
    for t, (x, y) in zip(targets, _xy(targets), strict=True):
        disc = Point(x, y).buffer(t.size_m / 2)
        assert area.contains(Point(x, y))
        assert all(not disc.intersects(h) for h in houses), (x, y)
    # And the unknown obstacles drawn after them keep off them too.
    spec = CampaignSpec(
        runs=1,
        vary=(parse_vary("world.random_targets=50"), parse_vary("world.unknown_obstacles=30")),
    )
    p = prepare_run(m, spec, 0)  # type: ignore[arg-type]
    rocks = [
        Polygon([FRAME.to_local(q.lat, q.lon) for q in o.points]) for o in p.mission.world.obstacles
    ]
    for t, (x, y) in zip(p.mission.world.targets, _xy(p.mission.world.targets), strict=True):
        assert all(not Point(x, y).buffer(t.size_m / 2).intersects(r) for r in rocks)
    build_world(p.mission)  # the simulator takes them


def test_targets_follow_the_value_of_the_areas_not_their_size() -> None:
    # B is half A's size with three times A's value: 3/4 of the targets fall in B. 4000 draws
    # put the share within 0.0068 (1 sigma) of 0.75; a draw by size (1/3) or uniform over the
    # fence would be far outside 0.72..0.78.
    m = _mission(obstacles=[])
    drawn, _ = add_random_targets(m, 4000, np.random.default_rng(2024))  # type: ignore[arg-type]
    xy = _xy(drawn.world.targets)
    in_b = (xy[:, 0] >= 100).mean()
    in_a = ((xy[:, 0] <= 40) & (xy[:, 1] >= 0)).mean()
    assert in_a + in_b == pytest.approx(1.0)
    assert 0.72 < in_b < 0.78
    # Uniform inside an area: each half of B holds half of B's targets (binomial, 3 sigma).
    b = xy[xy[:, 0] >= 100]
    north = (b[:, 1] >= 20).mean()
    assert abs(north - 0.5) < 3 * math.sqrt(0.25 / len(b))


def test_a_worthless_area_gets_none_and_without_areas_the_survey_area_holds_them() -> None:
    zero = [{"id": "z", "points": poly("z", AREA_A)["points"], "value": 0}]
    survey_ring = [(200, -50), (260, -50), (260, 50), (200, 50)]
    m = _mission(
        obstacles=[],
        interest_areas=zero,
        survey={"area": poly("s", survey_ring)["points"], "target_class": "person"},
    )
    drawn, _ = add_random_targets(m, 200, np.random.default_rng(5))  # type: ignore[arg-type]
    xy = _xy(drawn.world.targets)
    assert ((xy[:, 0] >= 200) & (xy[:, 0] <= 260) & (np.abs(xy[:, 1]) <= 50)).all()
    t = drawn.world.targets[0]
    assert (t.kind, t.size_m, t.height_m) == ("person", 0.5, 1.8)
    # No survey area: the geofence.
    m = _mission(obstacles=[], interest_areas=[], survey=None)
    drawn, _ = add_random_targets(m, 500, np.random.default_rng(6))  # type: ignore[arg-type]
    xy = _xy(drawn.world.targets)
    assert Polygon(FENCE).contains(Point(xy[:, 0].min(), xy[:, 1].min()))
    assert xy[:, 0].max() > 200 and xy[:, 0].min() < 0  # spread over the fence, not the areas
    assert drawn.world.targets[0].kind == "ied"


def test_interest_areas_are_clipped_to_the_geofence() -> None:
    half_out = [(250, -20), (400, -20), (400, 20), (250, 20)]  # the fence ends at x = 300
    m = _mission(
        obstacles=[], interest_areas=[{"id": "o", "points": poly("o", half_out)["points"]}]
    )
    drawn, _ = add_random_targets(m, 300, np.random.default_rng(8))  # type: ignore[arg-type]
    xy = _xy(drawn.world.targets)
    assert xy[:, 0].max() <= 300 and xy[:, 0].min() >= 250


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("world.random_targets=1.5", "--vary world.random_targets: 1.5 is not a whole count"),
        ("world.random_targets=2000", "not a number between 0 and 1000"),
        ("world.random_targets=many", "'many' is not a number between 0 and 1000"),
        ("world.random_targets=0.2:0.7", "range 0.2:0.7 holds no whole number"),
        ("world.random_targets=-1", "-1.0 is not a number between 0 and 1000"),
    ],
)
def test_bad_random_target_specs_are_named(text: str, message: str) -> None:
    with pytest.raises(ValueError, match=message.replace(".", r"\.")):
        check_vary(_mission(), parse_vary(text))  # type: ignore[arg-type]


def test_an_unknown_world_key_lists_random_targets_among_the_known_ones() -> None:
    with pytest.raises(ValueError, match=r"unknown key; .*world\.random_targets"):
        parse_vary("world.random_target=3")
    with pytest.raises(ValueError, match="uniform range '3:1' has LOW above HIGH"):
        parse_vary("world.random_targets=3:1")


def test_a_survey_area_outside_the_geofence_is_refused_by_name() -> None:
    away = [(1000, 1000), (1100, 1000), (1100, 1100), (1000, 1100)]
    m = _mission(interest_areas=[], survey={"area": poly("s", away)["points"]})
    with pytest.raises(ValueError, match="random_targets: the survey area lies outside"):
        check_vary(m, parse_vary("world.random_targets=3"))  # type: ignore[arg-type]


def test_the_summary_counts_identified_random_targets_per_run() -> None:
    # A person is identified within about 48 m: a route along the middle of a 60 m wide strip
    # sees most of the targets there.
    strip = [(0, -30), (120, -30), (120, 30), (0, 30)]
    m = mission(
        [route("p", [(0, 0), (120, 0)])],
        geofence={"points": poly("g", FENCE)["points"]},
        interest_areas=[{"id": "s", "points": poly("s", strip)["points"], "value": 1}],
        survey={"target_class": "person"},
    )
    spec = _spec("world.random_targets=3:6", runs=3, seed=1)
    rows = [simulate_prepared(prepare_run(m, spec, i)) for i in range(3)]
    assert all(r.status == "completed" for r in rows)
    assert [r.random_targets for r in rows] == [int(r.params["world.random_targets"]) for r in rows]
    assert all(0 < r.random_identified <= r.random_targets for r in rows)
    s = summarize(rows, spec, m)
    found = [r.random_identified for r in rows]
    assert s["targets_identified_mean"] == pytest.approx(np.mean(found))
    assert s["targets_identified_p10"] == pytest.approx(np.percentile(found, 10))
    assert s["targets"] == {}  # drawn targets are not the mission's own
    assert RunRow.from_dict(rows[0].to_dict()) == rows[0]
    # Without the key, the keys are not there.
    plain = CampaignSpec(runs=1)
    assert "targets_identified_mean" not in summarize(rows[:1], plain, m)
