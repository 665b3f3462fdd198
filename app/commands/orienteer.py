"""``weed orienteer FILE``: solve a classic orienteering instance with the planner's core."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any


def register(sub: Any) -> None:
    """Add the ``orienteer`` sub-command."""
    p: argparse.ArgumentParser = sub.add_parser(
        "orienteer",
        help="solve a classic orienteering instance (Tmax P, then x y score per point)",
        description=(
            "Solve an orienteering instance in the classic text format: first line 'Tmax P', "
            "then one 'x y score' line per point; point 0 is the start, point 1 the end, "
            "distances Euclidean. Prints the score, the length and the route."
        ),
    )
    p.add_argument("file", help="the instance file")
    p.add_argument("--seed", type=int, default=0, help="the solver's seed (default 0)")
    p.add_argument(
        "--time-limit", type=float, default=1.0, metavar="S", help="search time limit (default 1)"
    )
    p.add_argument("--solver", default="default", help="solver by name (default: pyvrp)")
    p.add_argument("--json", action="store_true", help='print {"score", "length", "route"}')
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Solve the instance and print the result; exit 2 on a file that cannot be read."""
    from weed_core.planner.op_format import read_instance
    from weed_core.planner.orienteering import solve_orienteering

    if not args.time_limit > 0:  # also NaN
        print(f"weed orienteer: --time-limit: must be > 0, got {args.time_limit}", file=sys.stderr)
        return 2
    try:
        instance = read_instance(Path(args.file))
    except ValueError as exc:
        print(f"weed orienteer: {exc}", file=sys.stderr)
        return 2
    try:
        result = solve_orienteering(
            instance.problem(), seed=args.seed, time_limit_s=args.time_limit, solver=args.solver
        )
    except ValueError as exc:  # the budget (Tmax) too short, or an unknown --solver
        print(f"weed orienteer: {args.file}: {exc}", file=sys.stderr)
        return 2
    out = {"score": result.score, "length": result.length, "route": list(result.route)}
    if args.json:
        print(json.dumps(out))
    else:
        print(
            f"score {result.score:g}, length {result.length:.4f} of Tmax {instance.tmax:g}, "
            f"{len(result.route)} points"
        )
        print("route: " + " ".join(map(str, result.route)))
    return 0
