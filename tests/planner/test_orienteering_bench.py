"""The orienteering core against the literature: Tsiligirides sets 1 and 2, best-known scores.

The instances and scores are the published ones (``tests/data/orienteering/SOURCES.md``); the
files are read by our reader, but each route is scored again here from the raw coordinates.
"""

from __future__ import annotations

import csv
import itertools
import math
import statistics
from pathlib import Path

import pytest

from weed_core.planner.op_format import read_instance
from weed_core.planner.orienteering import solve_orienteering

DATA = Path(__file__).resolve().parents[1] / "data" / "orienteering"


def _rows() -> list[dict[str, str]]:
    with (DATA / "best_known.csv").open() as f:
        return list(csv.DictReader(f))


def _raw_points(path: Path) -> tuple[float, list[tuple[float, float, float]]]:
    """Read the file the plain way (independent of the reader under test)."""
    lines = [ln.split() for ln in path.read_text().splitlines() if ln.strip()]
    return float(lines[0][0]), [(float(x), float(y), float(s)) for x, y, s in lines[1:]]


def _solve_and_check(row: dict[str, str]) -> float:
    """Solve one instance, check the route is feasible by hand, return score / best-known."""
    path = DATA / row["set"] / row["file"]
    tmax, pts = _raw_points(path)
    assert len(pts) == int(row["n_points"])
    # 2 s, the target's bound: unloaded the search stops itself within 1 s (it converges);
    # on a loaded machine the first second is not always enough.
    res = solve_orienteering(read_instance(path).problem(), seed=0, time_limit_s=2.0)
    route = res.route
    assert route[0] == 0 and route[-1] == 1
    assert len(set(route)) == len(route), f"{row['file']}: a point visited twice: {route}"
    length = sum(math.dist(pts[a][:2], pts[b][:2]) for a, b in itertools.pairwise(route))
    assert length <= tmax, f"{row['file']}: length {length} over Tmax {tmax}"
    assert res.length == pytest.approx(length, rel=1e-12)
    score = sum(pts[i][2] for i in route)
    assert res.score == score
    return score / float(row["best_known_score"])


@pytest.mark.parametrize(
    "name",
    [
        "tsiligirides_problem_1_budget_15.txt",  # the one OR-Tools' guided search got 56 % of
        "tsiligirides_problem_1_budget_70.txt",
        "tsiligirides_problem_2_budget_32.txt",
    ],
)
def test_a_few_classic_instances_reach_the_best_known_score(name: str) -> None:
    row = next(r for r in _rows() if r["file"] == name)
    assert _solve_and_check(row) >= 0.99


@pytest.mark.slow
def test_every_tsiligirides_instance_within_95_percent_and_99_on_average() -> None:
    rows = _rows()
    assert len(rows) == 29
    ratios = {r["file"]: _solve_and_check(r) for r in rows}
    worst = min(ratios, key=ratios.__getitem__)
    assert ratios[worst] >= 0.95, f"{worst}: {ratios[worst]:.3f} of best-known"
    assert statistics.mean(ratios.values()) >= 0.99
