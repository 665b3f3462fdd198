"""The orienteering core against the literature: Tsiligirides sets 1 and 2, best-known scores.

Solves every instance in ``tests/data/orienteering/`` (a copy of the shared benchmark folder)
and prints per instance the score, the best-known score, their ratio, the route's length
against Tmax and the wall time, then the mean and minimum ratio per set and overall. Targets
(issue 20): mean >= 99 % of best-known, none below 95 %, < 2 s each.

``--large``: then planner-sized instances with no published optimum (N nodes uniform in a 2 km
square, travel at 1.5 m/s, 30 s scans, prizes uniform 0-10, a 3240 s budget, a tour from node
0): the score at the time limit for four seeds, against the best of four seeds given 10 s each.
Usage: ``python bench/bench_orienteering.py [--solver NAME] [--time-limit S] [--seed N]
[--large N]``.
"""

from __future__ import annotations

import argparse
import csv
import statistics
import time
from pathlib import Path

import numpy as np

from weed_core.planner.op_format import read_instance
from weed_core.planner.orienteering import OrienteeringProblem, solve_orienteering

DATA = Path(__file__).resolve().parents[1] / "tests" / "data" / "orienteering"


def main() -> None:
    """Solve each benchmark instance and print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--solver", default="default")
    parser.add_argument("--time-limit", type=float, default=1.0, metavar="S")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--large", type=int, default=0, metavar="N", help="also N-node instances")
    args = parser.parse_args()
    classic(args)
    if args.large:
        large(args, args.large)


def large(args: argparse.Namespace, n: int) -> None:
    """Solve planner-sized random instances; print the score against a longer search's best."""
    rng = np.random.default_rng(1)
    xy = rng.uniform(0, 2000, (n, 2))
    cost = np.sqrt(((xy[:, None] - xy[None]) ** 2).sum(-1)) / 1.5  # [s] at 1.5 m/s
    problem = OrienteeringProblem(
        cost=cost,
        prize=rng.uniform(0, 10, n),
        service=np.full(n, 30.0),  # [s] a scan
        budget=3240.0,  # [s] one hour less a 10 % reserve
        start=0,
        end=0,
    )
    best = max(
        solve_orienteering(problem, seed=s, time_limit_s=10.0, solver=args.solver).score
        for s in range(4)
    )
    scores, times = [], []
    for s in range(4):
        t0 = time.perf_counter()
        res = solve_orienteering(problem, seed=s, time_limit_s=args.time_limit, solver=args.solver)
        times.append(time.perf_counter() - t0)
        scores.append(res.score)
        ratio = res.score / best
        print(f"{n} nodes, seed {s}: score {res.score:.1f} ({ratio:.3f}) {times[-1]:.2f} s")
    mean, low = statistics.mean(scores) / best, min(scores) / best
    print(
        f"{n} nodes: mean {mean:.3f}, min {low:.3f} of the best of 4 x 10 s ({best:.1f}); "
        f"{max(times):.2f} s max"
    )


def classic(args: argparse.Namespace) -> None:
    """Solve the Tsiligirides instances and print each against its best-known score."""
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
