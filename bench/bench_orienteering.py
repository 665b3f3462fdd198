"""The orienteering core against the literature: Tsiligirides sets 1 and 2, best-known scores.

Solves every instance in ``tests/data/orienteering/`` (a copy of the shared benchmark folder)
and prints per instance the score, the best-known score, their ratio, the route's length
against Tmax and the wall time, then the mean and minimum ratio per set and overall. Targets
(issue 20): mean >= 99 % of best-known, none below 95 %, < 2 s each. Usage:
``python bench/bench_orienteering.py [--solver NAME] [--time-limit S] [--seed N]``.
"""

from __future__ import annotations

import argparse
import csv
import statistics
import time
from pathlib import Path

from weed_core.planner.op_format import read_instance
from weed_core.planner.orienteering import solve_orienteering

DATA = Path(__file__).resolve().parents[1] / "tests" / "data" / "orienteering"


def main() -> None:
    """Solve each benchmark instance and print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--solver", default="default")
    parser.add_argument("--time-limit", type=float, default=1.0, metavar="S")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    with (DATA / "best_known.csv").open() as f:
        rows = list(csv.DictReader(f))
    ratios: dict[str, list[float]] = {}
    times: list[float] = []
    head = ("score", "best", "ratio", "length", "Tmax", "s")
    print(f"{'instance':40s} " + " ".join(f"{h:>6s}" for h in head))
    for row in rows:
        inst = read_instance(DATA / row["set"] / row["file"])
        t0 = time.perf_counter()
        res = solve_orienteering(
            inst.problem(), seed=args.seed, time_limit_s=args.time_limit, solver=args.solver
        )
        dt = time.perf_counter() - t0
        best = float(row["best_known_score"])
        ratio = res.score / best
        ratios.setdefault(row["set"], []).append(ratio)
        times.append(dt)
        print(
            f"{row['file']:40s} {res.score:6g} {best:6g} {ratio:6.3f} "
            f"{res.length:6.3f} {inst.tmax:6g} {dt:6.2f}"
        )
    everything = [r for rs in ratios.values() for r in rs]
    for name, rs in [*ratios.items(), ("all", everything)]:
        print(
            f"{name}: {len(rs)} instances, mean ratio {statistics.mean(rs):.4f}, "
            f"min ratio {min(rs):.4f}"
        )
    print(f"time per instance: mean {statistics.mean(times):.2f} s, max {max(times):.2f} s")


if __name__ == "__main__":
    main()
