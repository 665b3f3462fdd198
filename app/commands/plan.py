"""``weed plan MISSION --out PLANNED``: generate the survey's primary route, scans and backups."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any


def register(sub: Any) -> None:
    """Add the ``plan`` sub-command."""
    p: argparse.ArgumentParser = sub.add_parser(
        "plan",
        help="generate a survey plan (scan points, obstacle-free legs, backups)",
        description="Writes the mission with a generated primary route and backups, replacing "
        "its routes. Exit status: 0 planned, 2 bad input or no plan possible.",
    )
    p.add_argument("mission", help="mission file (native JSON, or any format `weed convert` reads)")
    p.add_argument("--out", required=True, help="write the chosen plan here (format by extension)")
    p.add_argument("--target", choices=("ied", "person", "vehicle"), help="class to identify")
    p.add_argument("--budget", type=float, metavar="S", help="time budget, s (default: mission's)")
    p.add_argument("--reserve", type=float, metavar="F", help="share of the budget kept unused")
    p.add_argument("--backups", type=int, default=2, metavar="K", help="backup routes (default 2)")
    p.add_argument(
        "--candidates", type=int, default=3, metavar="N", help="candidate plans made (default 3)"
    )
    p.add_argument(
        "--scan-points",
        type=int,
        default=300,
        metavar="N",
        help="candidate scan points offered to the solver (default 300)",
    )
    p.add_argument(
        "--evaluate",
        type=int,
        default=0,
        metavar="RUNS",
        help="simulate each candidate RUNS times with random targets and unknown obstacles",
    )
    p.add_argument("--seed", type=int, default=0, help="solver and campaign seed (default 0)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument("--quiet", action="store_true", help="no progress line on stderr")
    p.set_defaults(func=run)


class _Progress:
    """A one-line progress report on stderr (a terminal only), redrawn a few times a second."""

    def __init__(self, enabled: bool) -> None:
        self.enabled = enabled and sys.stderr.isatty()
        self._last = 0.0

    def __call__(self, fraction: float, message: str) -> None:
        now = time.monotonic()
        if not self.enabled or (now - self._last < 0.1 and fraction < 1.0):
            return
        self._last = now
        n = int(30 * fraction)
        sys.stderr.write(f"\r[{'#' * n}{'.' * (30 - n)}] {fraction:4.0%}  {message[:40]:<40}")
        sys.stderr.flush()

    def close(self) -> None:
        if self.enabled:
            sys.stderr.write("\n")


def _print_text(summary: dict[str, Any], out: str) -> None:
    s = summary
    print(
        f"planned {s['scan_points']} scan points, {s['waypoints']} waypoints: estimate "
        f"{s['estimate_s']:.0f} s of {s['budget_s']:.0f} s, coverage {100 * s['coverage']:.1f}% "
        f"({s['value_covered']:.3g} of {s['value_total']:.3g}) in {s['plan_time_s']:.1f} s"
    )
    for b in s["backups"]:
        print(
            f"  {b['id']}: overlap with the primary's corridor {100 * b['overlap']:.0f}%, "
            f"its detour in the replaced stretch's corridor {100 * b['detour_overlap']:.0f}%"
        )
    for i, c in enumerate(s["candidates"]):
        mark = "*" if c["chosen"] else " "
        line = f" {mark} {i + 1}. {c['label']}: {c['estimate_s']:.0f} s, {100 * c['coverage']:.1f}%"
        if "success_rate" in c:
            low, high = c["success_ci95"]
            line += (
                f", success {100 * c['success_rate']:.0f}% [{100 * low:.0f}-{100 * high:.0f}], "
                f"targets {c['targets_identified_mean']:.2f}, p90 {c['sim_time_p90_s']:.0f} s"
            )
        print(line)
    print(f"wrote {out}")


def run(args: argparse.Namespace) -> int:
    """Plan, write the chosen candidate, print the summary; 2 on bad input."""
    from weed_core.mission.errors import MissionError
    from weed_core.mission.formats import load_mission, write_mission
    from weed_core.planner import PlanError, PlanOptions, plan_mission

    options = PlanOptions(
        target_class=args.target,
        budget_s=args.budget,
        reserve_fraction=args.reserve,
        backups=args.backups,
        candidates=args.candidates,
        scan_points=args.scan_points,
        seed=args.seed,
    )
    bar = _Progress(not args.quiet)
    try:
        mission = load_mission(args.mission)
        result = plan_mission(mission, options, progress=bar)
        if args.evaluate:
            from weed_core.planner.evaluate import evaluate_candidates

            result = evaluate_candidates(result, args.evaluate, seed=args.seed, progress=bar)
        data = write_mission(result.best.mission, args.out).data
    except (MissionError, PlanError, ValueError) as exc:
        bar.close()
        print(f"error: {exc}", file=sys.stderr)
        return 2
    bar.close()
    Path(args.out).write_bytes(data)
    summary = result.summary()
    if args.json:
        print(json.dumps(summary))
    else:
        _print_text(summary, args.out)
    return 0
