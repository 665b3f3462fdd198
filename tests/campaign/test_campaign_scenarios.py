"""Campaign scenarios on small missions: what the statistics show about a plan."""

from __future__ import annotations

from simkit import BACKUP, FENCE_WORLD, GAP_BUILDINGS, PRIMARY, box, mission, route

from weed_core.campaign import CampaignSpec, local_engine, parse_vary, run_campaign

ENGINE = local_engine(2)


def test_a_blocked_route_without_a_backup_never_succeeds() -> None:
    m = mission([PRIMARY], obstacles=GAP_BUILDINGS, world=FENCE_WORLD)
    s = run_campaign(m, CampaignSpec(runs=4, seed=1), ENGINE)
    assert s["success_rate"] == 0.0
    assert s["outcomes"] == {"failed/blocked": 4}
    assert s["success_ci95"][0] == 0.0 and 0.3 < s["success_ci95"][1] < 0.7
    assert s["sim_time_s"] == {"p10": None, "p50": None, "p90": None}
    ends = [(r["end_lat"], r["end_lon"]) for r in s["rows"]]
    assert all(lat is not None and lon is not None for lat, lon in ends)


def test_the_same_blocked_route_with_a_backup_completes() -> None:
    m = mission([PRIMARY, BACKUP], obstacles=GAP_BUILDINGS, world=FENCE_WORLD)
    s = run_campaign(m, CampaignSpec(runs=4, seed=1), ENGINE)
    assert s["success_rate"] == 1.0 and s["outcomes"] == {"completed": 4}
    assert s["route_switch_rate"] == 1.0 and s["within_budget_rate"] == 1.0
    t = s["sim_time_s"]
    assert 0 < t["p10"] <= t["p50"] <= t["p90"] < m.settings.time_budget_s


def test_a_longer_progress_allowance_lets_the_robot_get_round_a_rock() -> None:
    # Going round the rock takes the robot well over 8 s without 3 m of progress; with a minute
    # it usually gets past. The campaign's sensitivity table must show that.
    rock = box("rock", 20, -2, 22, 1, kind="rock", height_m=1)
    m = mission([route("p", [(0, 0), (40, 0)])], world={"obstacles": [rock]})
    vary = parse_vary("settings.progress.time_allowance_s=8,60")
    s = run_campaign(m, CampaignSpec(runs=12, seed=4, vary=(vary,)), ENGINE)
    table = {e["value"]: e for e in s["sensitivity"][vary.key]}
    assert table[8.0]["runs"] + table[60.0]["runs"] == 12
    assert table[8.0]["runs"] >= 3 and table[60.0]["runs"] >= 3
    assert table[8.0]["success_rate"] == 0.0
    assert table[60.0]["success_rate"] >= 0.5
    short = [r for r in s["rows"] if r["params"][vary.key] == 8.0]
    assert all(r["reason"] == "blocked" for r in short)


def test_random_unknown_obstacles_lower_the_success_rate_of_a_tight_corridor() -> None:
    # A 12 m wide fenced corridor: cars parked at random soon leave no way through.
    from simkit import poly

    fence = [(-10, -6), (90, -6), (90, 6), (-10, 6)]
    m = mission(
        [route("p", [(0, 0), (80, 0)])],
        geofence={"points": poly("g", fence)["points"]},
        settings={"progress": {"time_allowance_s": 30}},
    )
    vary = parse_vary("world.unknown_obstacles=0,12")
    s = run_campaign(m, CampaignSpec(runs=8, seed=2, vary=(vary,)), ENGINE)
    table = {e["value"]: e for e in s["sensitivity"][vary.key]}
    assert table[0.0]["success_rate"] == 1.0
    assert table[12.0]["success_rate"] < table[0.0]["success_rate"]


def test_a_varied_budget_is_reported_per_run_and_each_run_is_held_to_its_own() -> None:
    m = mission([route("p", [(0, 0), (40, 0)])], settings={"time_budget_s": 600})
    vary = parse_vary("settings.time_budget_s=10,3600")
    s = run_campaign(m, CampaignSpec(runs=6, seed=3, vary=(vary,)), ENGINE)
    rows = s["rows"]
    assert sorted({r["time_budget_s"] for r in rows}) == [10.0, 3600.0]
    assert all(r["time_budget_s"] == r["params"][vary.key] for r in rows)
    # A run is within budget against its own budget, not the mission's 600 s.
    for r in rows:
        assert r["within_budget"] == (r["time_budget_s"] == 3600.0), r
    long = sum(r["time_budget_s"] == 3600.0 for r in rows)
    assert 0 < long < 6
    assert s["within_budget_rate"] == round(long / 6, 6)
    assert s["time_budget_s"] is None and s["time_budget_varied"] is True
    assert s["time_budget_range_s"] == [10.0, 3600.0]


def test_a_fixed_budget_is_the_one_the_runs_had() -> None:
    m = mission([route("p", [(0, 0), (40, 0)])], settings={"time_budget_s": 600})
    s = run_campaign(m, CampaignSpec(runs=2, seed=3), ENGINE)
    assert s["time_budget_s"] == 600.0 and s["time_budget_varied"] is False
    assert s["time_budget_range_s"] == [600.0, 600.0]
    assert all(r["time_budget_s"] == 600.0 for r in s["rows"])
