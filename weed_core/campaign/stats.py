"""A campaign's statistics: success with its Wilson interval, time percentiles, sensitivity.

Every finished run counts, errors included: an error is not a success. The 95 % interval of the
success rate is Wilson's score interval, which (unlike the normal approximation) stays inside
[0, 1] and is honest for 0 or N successes out of N, the usual case for a small campaign.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from typing import Any

import numpy as np

from weed_core.campaign.run import RunRow
from weed_core.campaign.spec import CampaignSpec, Param, Vary, is_integer_key
from weed_core.mission.estimate import BUDGET_RESERVE_FRACTION
from weed_core.mission.model import Mission

Z95 = 1.959963984540054  # the standard normal's 97.5 % quantile
UNIFORM_BINS = 4  # equal-width bins of a uniform range in the sensitivity table
MAX_WHOLE_VALUES = 8  # a whole-number range up to this many values is tabled value by value


def wilson_interval(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Return Wilson's score interval (low, high) of a success rate; (0, 1) when n is 0.

    >>> [round(v, 4) for v in wilson_interval(0, 10)]
    [0.0, 0.2775]
    >>> [round(v, 4) for v in wilson_interval(5, 10)]
    [0.2366, 0.7634]
    """
    if n <= 0:
        return (0.0, 1.0)
    p = successes / n
    z2 = z * z
    denom = 1.0 + z2 / n
    center = (p + z2 / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / denom
    # The bounds are exactly 0 and 1 at 0 and n successes; say so instead of rounding near them.
    low = 0.0 if successes == 0 else max(0.0, center - half)
    high = 1.0 if successes == n else min(1.0, center + half)
    return (low, high)


def percentiles(values: Sequence[float]) -> dict[str, float | None]:
    """Return p10, p50, p90 (linear interpolation), None each when there are no values."""
    if not values:
        return {"p10": None, "p50": None, "p90": None}
    q = np.percentile(np.asarray(values, dtype=np.float64), [10, 50, 90])
    return {
        "p10": round(float(q[0]), 3),
        "p50": round(float(q[1]), 3),
        "p90": round(float(q[2]), 3),
    }


def _rate(k: int, n: int) -> float | None:
    return round(k / n, 6) if n else None


def _whole_values(vary: Vary) -> list[int] | None:
    """Return the whole numbers a uniform key draws from, when they are few enough to table."""
    if not is_integer_key(vary.key):
        return None
    low, high = math.ceil(float(vary.values[0])), math.floor(float(vary.values[1]))
    count = high - low + 1
    return list(range(low, high + 1)) if 0 < count <= MAX_WHOLE_VALUES else None


def _bins(vary: Vary, rows: Sequence[RunRow]) -> list[dict[str, Any]]:
    """Return the success rate per equal-width bin of a uniform key, or per value of a few.

    A whole-number range of at most ``MAX_WHOLE_VALUES`` values gets one entry per value:
    four equal-width bins of 0:6 would put {0, 1}, {2}, {3, 4} and {5, 6} together, rates of
    unequal groups that read as a trend.
    """
    whole = _whole_values(vary)
    if whole is not None:
        return _choices(Vary(vary.key, "choice", tuple(float(v) for v in whole)), rows)
    low, high = float(vary.values[0]), float(vary.values[1])
    width = (high - low) / UNIFORM_BINS
    out = []
    for b in range(UNIFORM_BINS if width > 0 else 1):
        lo = low + b * width
        hi = high if b == UNIFORM_BINS - 1 or width == 0 else lo + width
        last = b == UNIFORM_BINS - 1 or width == 0

        def inside(v: Param, lo: float = lo, hi: float = hi, last: bool = last) -> bool:
            return isinstance(v, int | float) and lo <= v and (v <= hi if last else v < hi)

        sel = [r for r in rows if inside(r.params.get(vary.key, math.nan))]
        ok = sum(r.status == "completed" for r in sel)
        out.append(
            {
                "bin": [round(lo, 6), round(hi, 6)],
                "runs": len(sel),
                "success_rate": _rate(ok, len(sel)),
            }
        )
    return out


def _choices(vary: Vary, rows: Sequence[RunRow]) -> list[dict[str, Any]]:
    """Return the success rate per choice of a key."""
    out = []
    values: Sequence[Param] = vary.values
    if is_integer_key(vary.key):
        values = [int(v) if isinstance(v, float) and v.is_integer() else v for v in values]
    for value in values:
        sel = [r for r in rows if r.params.get(vary.key) == value]
        ok = sum(r.status == "completed" for r in sel)
        out.append({"value": value, "runs": len(sel), "success_rate": _rate(ok, len(sel))})
    return out


def sensitivity(rows: Sequence[RunRow], spec: CampaignSpec) -> dict[str, list[dict[str, Any]]]:
    """Return, per varied key, the success rate per bin (uniform) or per value (choice)."""
    return {
        v.key: (_bins(v, rows) if v.kind == "uniform" else _choices(v, rows)) for v in spec.vary
    }


BUDGET_KEY = "settings.time_budget_s"


def budget_summary(rows: Sequence[RunRow], spec: CampaignSpec, mission: Mission) -> dict[str, Any]:
    """Return the budget the runs were held to: one figure, or the range it was varied over.

    ``time_budget_s`` is the budget every run had, or None when it differed between runs;
    ``time_budget_range_s`` the lowest and highest budget of the runs (the spec's range before
    any run is in); ``time_budget_varied`` says which case it is.
    """
    vary = next((v for v in spec.vary if v.key == BUDGET_KEY), None)
    if vary is None:
        base = float(mission.settings.time_budget_s)
        return {
            "time_budget_s": base,
            "time_budget_varied": False,
            "time_budget_range_s": [base, base],
        }
    seen = [r.time_budget_s for r in rows if r.time_budget_s is not None]
    numbers = seen or [float(v) for v in vary.values if isinstance(v, int | float)]
    lo, hi = (round(min(numbers), 3), round(max(numbers), 3)) if numbers else (None, None)
    varied = len(set(vary.values)) > 1
    return {
        "time_budget_s": None if varied or lo is None else lo,
        "time_budget_varied": varied,
        "time_budget_range_s": [lo, hi],
    }


def summarize(rows: Sequence[RunRow], spec: CampaignSpec, mission: Mission) -> dict[str, Any]:
    """Return a campaign's summary: the DESIGN ``--json`` keys but engine and wall time."""
    n = len(rows)
    done = [r for r in rows if r.status == "completed"]
    low, high = wilson_interval(len(done), n)
    outcomes = Counter(r.outcome for r in rows)
    target_ids = [t.id for t in mission.world.targets]
    seen = Counter(t for r in rows for t in r.targets_identified)
    return {
        "runs": n,
        "runs_planned": spec.runs,
        "seed": spec.seed,
        "vary": [v.to_text() for v in spec.vary],
        "success_rate": _rate(len(done), n),
        "success_ci95": [round(low, 6), round(high, 6)],
        "ci_method": "wilson",
        "outcomes": dict(sorted(outcomes.items(), key=lambda kv: (-kv[1], kv[0]))),
        "sim_time_s": percentiles([r.sim_time_s for r in done]),
        **budget_summary(rows, spec, mission),
        # Completed by (1 - reserve) x budget: a run reaching the budget fails, so without the
        # reserve this would equal success_rate.
        "within_budget_rate": _rate(sum(r.within_budget for r in rows), n),
        "budget_reserve_fraction": BUDGET_RESERVE_FRACTION,
        "route_switch_rate": _rate(sum(r.route_switches > 0 for r in rows), n),
        "targets": {t: _rate(seen[t], n) for t in target_ids},
        **random_target_summary(rows, spec),
        "sensitivity": sensitivity(rows, spec),
    }


def random_target_summary(rows: Sequence[RunRow], spec: CampaignSpec) -> dict[str, Any]:
    """Return the random targets identified per run (mean, p10), when the campaign draws them.

    Every run counts, a failed or broken one with what it identified before it ended (an error
    with none): the figure is what a plan can be expected to find, not what its good runs do.
    ``targets_drawn_mean`` says how many were placed (fewer than asked when the area is full).
    """
    if not any(v.key == "world.random_targets" for v in spec.vary):
        return {}
    found = [float(r.random_identified) for r in rows]
    return {
        "targets_identified_mean": round(float(np.mean(found)), 6) if found else None,
        "targets_identified_p10": percentiles(found)["p10"],
        "targets_drawn_mean": round(float(np.mean([r.random_targets for r in rows])), 6)
        if rows
        else None,
    }
