"""Evaluation: a campaign per candidate, the best expected targets within the success floor."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from planner_maps import mission

from tests.cli_run import weed
from weed_core.mission.formats import write_mission
from weed_core.planner.evaluate import choose


def _e(success: float, targets: float) -> dict[str, float]:
    return {"success_rate": success, "targets_identified_mean": targets}


def test_most_targets_among_candidates_above_the_floor_is_chosen() -> None:
    evaluations = [_e(0.95, 2.0), _e(0.7, 9.0), _e(0.85, 3.5), _e(0.9, 3.5)]
    assert choose(evaluations, floor=0.8) == 2  # 9 targets but 70 %: below the floor
    assert choose([_e(0.5, 4.0), _e(0.6, 1.0)], floor=0.8) == 1  # none passes: most successful


@pytest.mark.slow
def test_weed_plan_evaluate_fills_the_campaign_figures(tmp_path: Path) -> None:
    m = mission([(60, 20, 12, 10)], interest=[("yard", 90, 40, 40, 40, 1.0)], budget_s=900)
    src = tmp_path / "m.mission.json"
    src.write_bytes(write_mission(m, "json").data)
    out = tmp_path / "planned.mission.json"
    args = ("plan", src, "--out", out, "--evaluate", "3", "--candidates", "2", "--json")
    res = weed(*args, "--target", "person", timeout=600)
    assert res.returncode == 0, res.stderr
    summary = json.loads(res.stdout)
    for cand in summary["candidates"]:
        assert 0.0 <= cand["success_rate"] <= 1.0
        low, high = cand["success_ci95"]
        assert low <= cand["success_rate"] <= high
        assert cand["targets_identified_mean"] >= 0.0
        assert cand["sim_time_p90_s"] is None or cand["sim_time_p90_s"] > 0
    assert sum(c["chosen"] for c in summary["candidates"]) == 1
    assert out.exists()


def test_weed_plan_bad_input_exits_2_naming_the_item(tmp_path: Path) -> None:
    m = mission([(0, 0, 20, 20)], interest=[("a", 80, 80, 20, 20, 1.0)])
    src = tmp_path / "m.mission.json"
    src.write_bytes(write_mission(m, "json").data)
    res = weed("plan", src, "--out", tmp_path / "out.mission.json", timeout=120)
    assert res.returncode == 2
    assert "origin" in res.stderr and "inside obstacle 'house-0'" in res.stderr
    assert not (tmp_path / "out.mission.json").exists()
