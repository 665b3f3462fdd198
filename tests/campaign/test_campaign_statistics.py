"""What a campaign's statistics claim: tables per value, independent keys, the budget's reserve."""

from __future__ import annotations

import numpy as np
from simkit import mission, route

from weed_core.campaign import (
    CampaignSpec,
    RunRow,
    local_engine,
    parse_vary,
    run_campaign,
    run_params,
    summarize,
)
from weed_core.mission.estimate import BUDGET_RESERVE_FRACTION

M = mission([route("p", [(0, 0), (30, 0)])], world={"targets": []})


def _rows(key: str, values: list[int], ok: set[int]) -> list[RunRow]:
    return [
        RunRow(
            index=i,
            seed=i,
            status="completed" if v in ok else "failed",
            reason=None if v in ok else "blocked",
            params={key: v},
        )
        for i, v in enumerate(values)
    ]


def test_a_short_whole_number_range_is_tabled_one_entry_per_value() -> None:
    # docs/campaigns.md: a whole-number range of at most 8 values gets one entry per value.
    vary = parse_vary("world.unknown_obstacles=0:6")
    spec = CampaignSpec(runs=14, vary=(vary,))
    values = [0, 1, 2, 3, 4, 5, 6] * 2
    s = summarize(_rows(vary.key, values, ok={0, 1, 2}), spec, M)
    table = s["sensitivity"][vary.key]
    assert [e["value"] for e in table] == [0, 1, 2, 3, 4, 5, 6]
    assert all(e["runs"] == 2 for e in table)
    assert [e["success_rate"] for e in table] == [1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0]


def test_a_long_whole_number_range_and_a_real_range_keep_four_bins() -> None:
    wide = parse_vary("world.unknown_obstacles=0:20")  # 21 values: too many to table one by one
    spec = CampaignSpec(runs=21, vary=(wide,))
    s = summarize(_rows(wide.key, list(range(21)), ok=set(range(10))), spec, M)
    table = s["sensitivity"][wide.key]
    assert [e["bin"] for e in table] == [[0, 5], [5, 10], [10, 15], [15, 20]]
    assert sum(e["runs"] for e in table) == 21
    real = parse_vary("robot.gps.sigma_m=0:6")  # not whole numbers: bins whatever the range
    s = summarize([], CampaignSpec(runs=1, vary=(real,)), M)
    assert len(s["sensitivity"][real.key]) == 4 and "bin" in s["sensitivity"][real.key][0]


def test_varied_keys_draw_independently_of_each_other_and_of_their_order() -> None:
    # Every key has its own stream: two keys over the same range never move together, and the
    # order keys are given in (or adding one) changes no key's draws. One shared stream per run
    # fails this: the same seed gives equal draws, a sequential stream shifts with the order.
    a = parse_vary("robot.gps.sigma_m=0:1")
    b = parse_vary("settings.sonar.avoid_duration_s=0:1")
    n = 2000
    both = [run_params(CampaignSpec(runs=n, seed=5, vary=(a, b)), i) for i in range(n)]
    xa = np.array([d[a.key] for d in both], dtype=float)
    xb = np.array([d[b.key] for d in both], dtype=float)
    assert np.count_nonzero(xa == xb) == 0
    assert abs(float(np.corrcoef(xa, xb)[0, 1])) < 0.1
    # Neither key predicts the next run's other key either (a stream read in turn would).
    assert abs(float(np.corrcoef(xa[1:], xb[:-1])[0, 1])) < 0.1
    swapped = [run_params(CampaignSpec(runs=n, seed=5, vary=(b, a)), i) for i in range(n)]
    assert swapped == both
    alone_b = [run_params(CampaignSpec(runs=n, seed=5, vary=(b,)), i)[b.key] for i in range(n)]
    assert alone_b == list(xb)


def test_within_budget_rate_counts_runs_that_kept_the_reserve_not_every_success() -> None:
    # 40 m at the conservative 0.8 m/s takes about 52 s: inside a 60 s budget (a success) but
    # past its 48 s without the 20 % reserve, so the two rates must differ.
    assert BUDGET_RESERVE_FRACTION == 0.2
    engine = local_engine(1)
    tight = mission([route("p", [(0, 0), (40, 0)])], settings={"time_budget_s": 60})
    s = run_campaign(tight, CampaignSpec(runs=2, seed=1), engine)
    assert s["success_rate"] == 1.0
    assert all(0.8 * 60 < r["sim_time_s"] <= 60 for r in s["rows"]), s["rows"]
    assert s["within_budget_rate"] == 0.0 and s["budget_reserve_fraction"] == 0.2
    roomy = mission([route("p", [(0, 0), (40, 0)])], settings={"time_budget_s": 600})
    s = run_campaign(roomy, CampaignSpec(runs=2, seed=1), engine)
    assert s["success_rate"] == 1.0 and s["within_budget_rate"] == 1.0
