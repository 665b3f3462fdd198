"""``weed campaign MISSION --runs N``: run a mission many times, report how likely it succeeds."""

from __future__ import annotations

import argparse
import json
import os
import sys
import threading
import time
from typing import Any

from app.interrupt import Interrupted, run_cancellable
from weed_core.mission.errors import MissionError
from weed_core.mission.formats import load_mission


def register(sub: Any) -> None:
    """Add the ``campaign`` sub-command."""
    p: argparse.ArgumentParser = sub.add_parser(
        "campaign",
        help="run a mission many times (Monte Carlo, sweeps) and summarize the outcomes",
        description=(
            "Run i uses seed SEED+i; its varied values and random world are drawn from (SEED, i), "
            "so results do not depend on --workers or the engine. Exit status: 0 done, "
            "2 bad input, 130 interrupted."
        ),
    )
    p.add_argument("mission", help="mission file (native JSON, or any format `weed convert` reads)")
    p.add_argument("--runs", type=int, required=True, help="number of runs")
    p.add_argument("--seed", type=int, default=0, help="seed of run 0 (default 0)")
    p.add_argument("--workers", type=int, help="local worker processes (default: CPU count)")
    p.add_argument(
        "--scheduler",
        help="Dask scheduler address, e.g. tcp://host:8786 (default: $WEED_DASK_SCHEDULER; "
        "without either, a local process pool)",
    )
    p.add_argument(
        "--vary",
        action="append",
        default=[],
        metavar="KEY=SPEC",
        help="vary a parameter: SPEC is A:B (uniform), A,B,C (choice) or one value; KEY is "
        "robot.<config path>, settings.<settings path>, speed_profile, "
        "world.unknown_obstacles, world.obstacle_jitter_m or world.random_targets (repeatable)",
    )
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument("--out", metavar="DIR", help="write runs.csv and summary.json to DIR")
    p.add_argument("--quiet", action="store_true", help="no progress bar on stderr")
    p.set_defaults(func=run)


class CampaignBar:
    """Runs done, success so far and ETA on one stderr line, on a terminal only."""

    def __init__(self, total: int, enabled: bool) -> None:
        self.enabled = enabled and sys.stderr.isatty()
        self.total, self.done, self.ok = total, 0, 0
        self.t0 = time.monotonic()
        self._last = 0.0

    def __call__(self, row: Any) -> None:
        """Count a finished row and redraw at most ten times a second."""
        self.done += 1
        self.ok += row.status == "completed"
        now = time.monotonic()
        if not self.enabled or (now - self._last < 0.1 and self.done < self.total):
            return
        self._last = now
        rate = self.done / max(now - self.t0, 1e-9)
        eta = (self.total - self.done) / rate
        n = int(30 * self.done / self.total)
        sys.stderr.write(
            f"\r[{'#' * n}{'.' * (30 - n)}] {self.done}/{self.total} runs, "
            f"success {self.ok / self.done:4.0%}, ETA {eta:5.0f} s "
        )
        sys.stderr.flush()

    def close(self) -> None:
        """End the bar's line."""
        if self.enabled and self.done:
            sys.stderr.write("\n")


def _fmt_rate(r: float | None) -> str:
    return "n/a" if r is None else f"{r:.1%}"


def print_human(s: dict[str, Any]) -> None:
    """Print a summary for a person: success with interval, outcomes, times, sensitivity."""
    lo, hi = s["success_ci95"]
    print(
        f"{s['runs']} runs on {s['engine']}: success {_fmt_rate(s['success_rate'])} "
        f"(95% Wilson interval {lo:.1%} to {hi:.1%})"
        + ("  [cancelled]" if s.get("cancelled") else "")
    )
    print("  outcomes: " + ", ".join(f"{k} {v}" for k, v in s["outcomes"].items()))
    t = s["sim_time_s"]
    if t["p50"] is not None:
        print(
            f"  completion time p10 {t['p10']:.0f} s, p50 {t['p50']:.0f} s, p90 {t['p90']:.0f} s"
            f" (budget {s['time_budget_s']:.0f} s;"
            f" finished with the {100 * s['budget_reserve_fraction']:.0f} % reserve left"
            f" {_fmt_rate(s['within_budget_rate'])})"
        )
    print(f"  route switched in {_fmt_rate(s['route_switch_rate'])} of runs")
    for tid, rate in s["targets"].items():
        print(f"  target {tid} identified in {_fmt_rate(rate)}")
    if s.get("targets_identified_mean") is not None:
        print(
            f"  random targets identified: mean {s['targets_identified_mean']:.2f}"
            f" of {s['targets_drawn_mean']:.2f} drawn, p10 {s['targets_identified_p10']:g}"
        )
    for key, table in s["sensitivity"].items():
        print(f"  {key}:")
        for e in table:
            label = f"{e['bin'][0]:g} .. {e['bin'][1]:g}" if "bin" in e else f"{e['value']}"
            print(f"    {label:>20}  {e['runs']:5d} runs  success {_fmt_rate(e['success_rate'])}")
    print(f"  {s['wall_time_s']:.1f} s wall, {s['runs_per_s']} runs/s")


def run(args: argparse.Namespace) -> int:
    """Run the campaign and print its summary; exit 0, 2 on bad input, 130 when interrupted."""
    from weed_core.campaign import (
        CampaignSpec,
        check_vary,
        dask_engine,
        local_engine,
        parse_vary,
        run_campaign,
        write_outputs,
    )

    try:
        mission = load_mission(args.mission)
        spec = CampaignSpec(
            runs=args.runs, seed=args.seed, vary=tuple(parse_vary(t) for t in args.vary)
        )
        for v in spec.vary:
            check_vary(mission, v)
        if args.workers is not None and args.workers < 1:
            raise ValueError(f"--workers: must be at least 1, got {args.workers}")
    except (MissionError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    address = args.scheduler or os.environ.get("WEED_DASK_SCHEDULER", "")
    engine = dask_engine(address) if address else local_engine(args.workers)
    bar = CampaignBar(spec.runs, not args.quiet and not args.json)
    cancel = threading.Event()

    def work() -> dict[str, Any]:
        return run_campaign(mission, spec, engine, on_row=bar, cancel=cancel)

    # The campaign runs in a thread so Ctrl-C here only sets cancel: the engine then stops
    # its workers within a second and the runs already finished are still summarized (a
    # second Ctrl-C stops at once). app.interrupt says why this is not a KeyboardInterrupt.
    try:
        summary, interrupted = run_cancellable(work, cancel, name="weed-campaign")
    except RuntimeError as exc:  # an engine that cannot start (an unreachable scheduler)
        bar.close()
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except Interrupted:
        bar.close()
        print("interrupted again: stopped without the summary", file=sys.stderr)
        return 130
    except Exception as exc:  # anything else still ends with a message, not a traceback
        bar.close()
        print(f"error: the campaign stopped: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 2
    bar.close()
    # A Ctrl-C that came as the last run finished changes nothing: the campaign is complete.
    interrupted = interrupted and bool(summary.get("cancelled"))
    if interrupted:
        print(f"interrupted: {summary['runs']} of {spec.runs} runs finished", file=sys.stderr)
    if args.out:
        write_outputs(args.out, summary, spec)
    if args.json:
        print(json.dumps({k: v for k, v in summary.items() if k != "rows"}))
    else:
        print_human(summary)
        if args.out:
            print(f"  wrote {os.path.join(args.out, 'runs.csv')} and summary.json")
    return 130 if interrupted else 0
