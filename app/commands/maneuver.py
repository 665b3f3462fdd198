"""``weed maneuver``: run one of the paper's section 5 maneuvers through the closed loop."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

from weed_core.robot import RobotConfig
from weed_core.robot.maneuvers import MANEUVERS, run_maneuver


def register(sub: Any) -> None:
    """Add the ``maneuver`` sub-command."""
    p: argparse.ArgumentParser = sub.add_parser(
        "maneuver",
        help="run a section 5 maneuver (linear-spin, curvilinear-spin, panning)",
        description="\n".join(f"{m.name}: {m.description}" for m in MANEUVERS.values()),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("name", choices=sorted(MANEUVERS), help="which maneuver")
    p.add_argument("--duration", type=float, metavar="S", help="seconds (default: the preset's)")
    p.add_argument("--csv", metavar="FILE", help="write one row per control step")
    p.add_argument("--plot", metavar="FILE.png", help="draw the paths to scale")
    p.add_argument("--out", metavar="RUN.mcap", help="write the run as an MCAP log")
    p.add_argument("--config", metavar="FILE", help="a RobotConfig JSON file")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the maneuver and write what was asked for."""
    if args.duration is not None and not (args.duration > 0 and math.isfinite(args.duration)):
        print(
            f"weed maneuver: --duration must be positive seconds, got {args.duration}",
            file=sys.stderr,
        )
        return 2
    try:
        config = RobotConfig.from_file(args.config) if args.config else RobotConfig()
    except (OSError, ValueError) as exc:
        print(f"weed maneuver: --config {args.config}: {exc}", file=sys.stderr)
        return 2
    recorder = None
    if args.out:
        from weed_core.runlog import McapRecorder

        try:
            recorder = McapRecorder(Path(args.out))
        except OSError as exc:
            print(f"weed maneuver: --out {args.out}: {exc}", file=sys.stderr)
            return 2
    try:
        result = run_maneuver(args.name, args.duration, config, recorder)
    finally:
        if recorder is not None:
            recorder.close()
    summary = result.summary()
    from weed_core.robot.maneuver_output import plot, write_csv

    if args.csv:
        print(f"csv: {write_csv(result, args.csv)}")
    if args.plot:
        print(f"plot: {plot(result, args.plot)}")
    if args.out:
        print(f"log: {args.out}")
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        dx, dy = summary["displacement_m"]
        print(
            f"{args.name}: {summary['duration_s']:.2f} s, moved ({dx:.3f}, {dy:.3f}) m, "
            f"turned {math.degrees(summary['turn_rad']):.1f} deg, "
            f"{summary['module_flips']} module flips, max slip {summary['max_slip_mps']:.3f} m/s"
        )
    return 0
