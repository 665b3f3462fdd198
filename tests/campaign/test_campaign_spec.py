"""Campaign specs: ``--vary`` parsing and checking, per-run draws, the statistics."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st
from simkit import mission, route

from weed_core.campaign import (
    CampaignSpec,
    RunRow,
    check_vary,
    parse_vary,
    run_params,
    summarize,
    wilson_interval,
)
from weed_core.campaign.spec import apply_params

M = mission([route("p", [(0, 0), (30, 0)])], world={"targets": []})


def test_parse_vary_reads_uniform_choice_and_value() -> None:
    u = parse_vary("robot.gps.sigma_m=0.5:2")
    assert (u.key, u.kind, u.values) == ("robot.gps.sigma_m", "uniform", (0.5, 2.0))
    c = parse_vary("speed_profile=conservative,maximum,1.2")
    assert (c.kind, c.values) == ("choice", ("conservative", "maximum", 1.2))
    v = parse_vary("world.unknown_obstacles=3")
    assert (v.kind, v.values) == ("value", (3.0,))
    assert parse_vary(u.to_text()) == u and parse_vary(c.to_text()) == c


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("robot.gps.sigma_m", "expected KEY=SPEC"),
        ("=1", "expected KEY=SPEC"),
        ("robot.gps.sigma_m=", "empty SPEC"),
        ("robot.gps.sigma_m=2:1", "LOW above HIGH"),
        ("robot.gps.sigma_m=a:1", "two numbers"),
        ("robot.gps.sigma_m=1:2:3", "two numbers"),
        ("robot.gps.sigma_m=1,,2", "empty choice"),
        ("robot.gps.sigma_m=nan:1", "two numbers"),
        ("gps.sigma_m=1", "unknown key"),
    ],
)
def test_parse_vary_refuses_bad_text_naming_the_key(text: str, needle: str) -> None:
    with pytest.raises(ValueError, match=needle) as err:
        parse_vary(text)
    assert str(err.value).startswith("--vary ")


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("robot.gps.nope=1", "no such setting"),
        ("robot.gps=1", "names a group"),
        ("settings.progress.nope=1:2", "no such setting"),
        ("settings.robot.gps.sigma_m=1", "no such setting"),
        ("robot.gps.sigma_m=-1:2", "refused"),
        ("settings.progress.time_allowance_s=fast", "refused"),
        ("speed_profile=ludicrous", "refused"),
        ("world.unknown_obstacles=-1", "between 0"),
        ("world.unknown_obstacles=1.5", "whole count"),
        ("world.obstacle_jitter_m=big", "not a number"),
        ("robot.sonar.count=0.2:0.8", "no whole number"),
    ],
)
def test_check_vary_refuses_what_the_mission_cannot_take(text: str, needle: str) -> None:
    with pytest.raises(ValueError, match=needle) as err:
        check_vary(M, parse_vary(text))
    assert text.split("=")[0] in str(err.value)


def test_check_vary_accepts_robot_settings_speed_and_world_keys() -> None:
    for text in (
        "robot.gps.sigma_m=0.5:2",
        "robot.thermal.ambient_c=15,35",
        "settings.progress.time_allowance_s=20:90",
        "settings.perfect_sensing=true,false",
        "speed_profile=conservative,maximum",
        "world.unknown_obstacles=0:5",
        "world.obstacle_jitter_m=0.5",
    ):
        check_vary(M, parse_vary(text))


def test_run_params_depend_on_seed_and_index_only() -> None:
    a = parse_vary("robot.gps.sigma_m=0.5:2")
    b = parse_vary("speed_profile=conservative,maximum")
    spec = CampaignSpec(runs=50, seed=7, vary=(a, b))
    draws = [run_params(spec, i) for i in range(50)]
    assert draws == [run_params(spec, i) for i in range(50)]
    assert all(0.5 <= d[a.key] <= 2.0 for d in draws)  # type: ignore[operator]
    assert {d[b.key] for d in draws} == {"conservative", "maximum"}
    # Adding a key leaves the other keys' draws alone; another seed changes them.
    alone = CampaignSpec(runs=50, seed=7, vary=(a,))
    assert [run_params(alone, i)[a.key] for i in range(50)] == [d[a.key] for d in draws]
    other = CampaignSpec(runs=50, seed=8, vary=(a,))
    assert [run_params(other, i)[a.key] for i in range(50)] != [d[a.key] for d in draws]


def test_integer_keys_draw_whole_numbers_over_the_whole_range() -> None:
    spec = CampaignSpec(runs=200, vary=(parse_vary("world.unknown_obstacles=1:3"),))
    values = [run_params(spec, i)["world.unknown_obstacles"] for i in range(200)]
    assert set(values) == {1, 2, 3} and all(isinstance(v, int) for v in values)


def test_apply_params_sets_robot_settings_and_every_route_speed() -> None:
    two = mission([route("p", [(0, 0), (30, 0)]), route("b", [(0, 0), (0, 30)])])
    out = apply_params(
        two,
        {
            "robot.gps.sigma_m": 1.5,
            "settings.progress.time_allowance_s": 12.0,
            "speed_profile": "maximum",
        },
    )
    assert out.settings.robot == {"gps": {"sigma_m": 1.5}}
    assert out.settings.progress.time_allowance_s == 12.0
    assert [r.speed for r in out.routes] == ["maximum", "maximum"]
    assert two.settings.robot == {}  # the original is untouched


def test_spec_refuses_bad_runs_seed_and_duplicate_keys() -> None:
    with pytest.raises(ValueError, match="runs"):
        CampaignSpec(runs=0)
    with pytest.raises(ValueError, match="seed"):
        CampaignSpec(runs=1, seed=-1)
    v = parse_vary("robot.gps.sigma_m=1")
    with pytest.raises(ValueError, match="more than once"):
        CampaignSpec(runs=1, vary=(v, v))
    spec = CampaignSpec(runs=3, seed=4, vary=(v,))
    assert CampaignSpec.from_dict(spec.to_dict()) == spec


def test_wilson_interval_matches_known_values() -> None:
    # Reference values from the closed form (Wilson 1927), e.g. 0/10 -> [0, 0.2775].
    lo, hi = wilson_interval(0, 10)
    assert lo == 0.0 and hi == pytest.approx(0.27753, abs=1e-4)
    lo, hi = wilson_interval(10, 10)
    assert lo == pytest.approx(0.72247, abs=1e-4) and hi == 1.0
    lo, hi = wilson_interval(81, 263)
    assert (lo, hi) == (pytest.approx(0.2553, abs=1e-3), pytest.approx(0.3662, abs=1e-3))
    assert wilson_interval(0, 0) == (0.0, 1.0)


@given(st.integers(1, 10_000).flatmap(lambda n: st.tuples(st.integers(0, n), st.just(n))))
def test_wilson_interval_holds_the_rate_inside_zero_one(kn: tuple[int, int]) -> None:
    k, n = kn
    lo, hi = wilson_interval(k, n)
    assert 0.0 <= lo <= k / n <= hi <= 1.0
    assert hi - lo <= 2 * 1.96 / math.sqrt(n) + 1e-9  # never wider than the normal bound's cap


def _row(i: int, status: str, reason: str | None, t: float, **kw: object) -> RunRow:
    return RunRow(index=i, seed=i, status=status, reason=reason, sim_time_s=t, **kw)  # type: ignore[arg-type]


def test_summarize_counts_outcomes_times_targets_and_sensitivity() -> None:
    m = mission(
        [route("p", [(0, 0), (30, 0)])],
        world={"targets": [{"id": "t1", "lat": 51.18, "lon": -2.03}]},
    )
    spec = CampaignSpec(runs=5, vary=(parse_vary("speed_profile=conservative,maximum"),))
    rows = [
        _row(0, "completed", None, 100.0, within_budget=True, targets_identified=("t1",),
             params={"speed_profile": "conservative"}),
        _row(1, "completed", None, 200.0, within_budget=True, route_switches=1,
             params={"speed_profile": "conservative"}),
        _row(2, "failed", "blocked", 50.0, params={"speed_profile": "maximum"}),
        _row(3, "failed", "overheated", 70.0, params={"speed_profile": "maximum"}),
        _row(4, "error", "ValueError: boom", 0.0, params={"speed_profile": "maximum"}),
    ]  # fmt: skip
    s = summarize(rows, spec, m)
    assert s["runs"] == 5 and s["success_rate"] == 0.4
    assert s["success_ci95"] == [round(v, 6) for v in wilson_interval(2, 5)]
    assert s["outcomes"] == {
        "completed": 2,
        "error": 1,
        "failed/blocked": 1,
        "failed/overheated": 1,
    }
    assert s["sim_time_s"] == {"p10": 110.0, "p50": 150.0, "p90": 190.0}
    assert s["within_budget_rate"] == 0.4 and s["route_switch_rate"] == 0.2
    assert s["targets"] == {"t1": 0.2}
    table = s["sensitivity"]["speed_profile"]
    assert table == [
        {"value": "conservative", "runs": 2, "success_rate": 1.0},
        {"value": "maximum", "runs": 3, "success_rate": 0.0},
    ]
    back = [RunRow.from_dict(r.to_dict()) for r in rows]
    assert back == rows
