"""Which plan to trust: a campaign per candidate with random targets and unknown obstacles.

Each candidate's mission is run ``runs`` times (run ``i`` with seed ``seed + i``, the same
seeds for every candidate, so they meet the same draws) with ``world.random_targets`` targets
of the survey's class drawn in the interest areas (by value) and ``world.unknown_obstacles``
obstacles the planner did not know. The figures per candidate: ``success_rate`` and its Wilson
``success_ci95``, ``targets_identified_mean`` and ``sim_time_p90_s`` (completed runs). The
chosen candidate has the most expected targets among those whose success rate reaches the
floor; when none does, the most successful one.
"""

from __future__ import annotations

from typing import Any

from weed_core.campaign import CampaignSpec, local_engine, parse_vary, run_campaign
from weed_core.planner.plan import with_evaluation
from weed_core.planner.result import CancelFlag, PlanResult, ProgressFn

RANDOM_TARGETS = 20  # targets drawn per run
UNKNOWN_OBSTACLES = 30  # obstacles the planner does not know, per run
SUCCESS_FLOOR = 0.8  # a candidate below this success rate is chosen only when all are


def campaign_spec(runs: int, seed: int, targets: int, unknown: int) -> CampaignSpec:
    """Return the evaluation campaign's spec."""
    vary = [parse_vary(f"world.random_targets={targets}")]
    if unknown > 0:
        vary.append(parse_vary(f"world.unknown_obstacles={unknown}"))
    return CampaignSpec(runs=runs, seed=seed, vary=tuple(vary))


def figures(summary: dict[str, Any]) -> dict[str, Any]:
    """Return the candidate figures of a campaign summary."""
    p90 = (summary.get("sim_time_s") or {}).get("p90")
    return {
        "success_rate": summary.get("success_rate"),
        "success_ci95": summary.get("success_ci95"),
        "targets_identified_mean": summary.get("targets_identified_mean"),
        "sim_time_p90_s": p90,
        "within_budget_rate": summary.get("within_budget_rate"),
    }


def choose(evaluations: list[dict[str, Any]], floor: float = SUCCESS_FLOOR) -> int:
    """Return the index of the best candidate: most targets within the success floor."""
    ok = [i for i, e in enumerate(evaluations) if (e["success_rate"] or 0.0) >= floor]
    if ok:
        return max(ok, key=lambda i: (evaluations[i]["targets_identified_mean"] or 0.0, -i))
    return max(range(len(evaluations)), key=lambda i: (evaluations[i]["success_rate"] or 0.0, -i))


def evaluate_candidates(
    result: PlanResult,
    runs: int,
    *,
    seed: int = 0,
    targets: int = RANDOM_TARGETS,
    unknown: int = UNKNOWN_OBSTACLES,
    workers: int | None = 1,
    progress: ProgressFn | None = None,
    cancel: CancelFlag | None = None,
) -> PlanResult:
    """Run the evaluation campaign of every candidate; return the result with a new choice."""
    import threading
    import time

    started = time.perf_counter()
    spec = campaign_spec(runs, seed, targets, unknown)
    engine = local_engine(workers)
    stop = threading.Event()
    evaluations = []
    total = runs * len(result.candidates)
    done = 0
    for k, cand in enumerate(result.candidates):

        def on_row(_row: Any, k: int = k) -> None:
            nonlocal done
            done += 1
            if cancel is not None and cancel.is_set():
                stop.set()
            if progress is not None:
                progress(done / total, f"evaluating candidate {k + 1}: run {done} of {total}")

        summary = run_campaign(cand.mission, spec, engine, on_row=on_row, cancel=stop)
        if stop.is_set():
            from weed_core.planner.errors import PlanCancelled

            raise PlanCancelled("the evaluation campaigns")
        evaluations.append(figures(summary))
    wall = time.perf_counter() - started
    return with_evaluation(result, choose(evaluations), evaluations, wall)
