"""``weed simulate MISSION``: run a mission in the simulator and print its summary."""

from __future__ import annotations

import argparse
import json
import sys
import time
from typing import Any

from weed_core.mission.errors import MissionError
from weed_core.mission.formats import load_mission


def register(sub: Any) -> None:
    """Add the ``simulate`` sub-command."""
    p: argparse.ArgumentParser = sub.add_parser(
        "simulate",
        help="simulate a mission and print its summary",
        description="Exit status: 0 completed, 1 the mission failed, 2 bad input.",
    )
    p.add_argument("mission", help="mission file (native JSON, or any format `weed convert` reads)")
    p.add_argument("--seed", type=int, default=0, help="random seed of the run (default 0)")
    p.add_argument("--out", help="write the run log to this MCAP file")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument("--quiet", action="store_true", help="no progress bar on stderr")
    m = p.add_argument_group(
        "as a MAVLink vehicle",
        "Run as a MAVLink rover (system 1, component 1) that ground stations upload to, start "
        "and watch; at real time, or --rate simulated seconds per wall second.",
    )
    m.add_argument(
        "--mavlink",
        action="append",
        metavar="ENDPOINT",
        help="pymavlink endpoint (udpin:HOST:PORT, udpout:HOST:PORT, tcp:HOST:PORT, "
        "/dev/ttyUSB0,57600); repeat it for several ground stations",
    )
    m.add_argument(
        "--rate", type=float, default=1.0, help="simulated seconds per wall second (default 1)"
    )
    m.add_argument(
        "--wait-upload",
        action="store_true",
        help="hold until a ground station uploads a mission and starts it (MISSION_START or "
        "mode AUTO); without it the file's mission starts at once",
    )
    g = p.add_argument_group(
        "replaying a campaign run",
        "Re-simulate run I of a campaign exactly (its varied values and random world), e.g. "
        "with --out for its log: give the campaign's summary.json, or the campaign's --seed "
        "and --vary.",
    )
    g.add_argument("--campaign-run", type=int, metavar="I", help="run index in the campaign")
    g.add_argument("--campaign", metavar="SUMMARY", help="the campaign's summary.json (--out DIR)")
    g.add_argument(
        "--vary", action="append", default=[], metavar="KEY=SPEC", help="as for campaign"
    )
    p.set_defaults(func=run)


class ProgressBar:
    """A one-line progress bar on stderr, redrawn at most a few times a second."""

    def __init__(self, enabled: bool) -> None:
        # A carriage-return bar only makes sense on a terminal; CI logs get none.
        self.enabled = enabled and sys.stderr.isatty()
        self._last = 0.0

    def __call__(self, fraction: float, sim_time_s: float) -> None:
        """Redraw the bar."""
        now = time.monotonic()
        if not self.enabled or (now - self._last < 0.1 and fraction < 1.0):
            return
        self._last = now
        n = int(30 * fraction)
        sys.stderr.write(f"\r[{'#' * n}{'.' * (30 - n)}] {fraction:4.0%}  t={sim_time_s:7.0f} s")
        sys.stderr.flush()

    def close(self) -> None:
        """End the bar's line."""
        if self.enabled:
            sys.stderr.write("\n")


def _campaign_run(mission: Any, args: argparse.Namespace) -> tuple[Any, int, Any]:
    """Return the (mission, seed, robot config) of run ``--campaign-run`` of a campaign."""
    from weed_core.campaign import CampaignSpec, check_vary, parse_vary, prepare_run

    index = args.campaign_run
    if args.campaign:
        try:
            with open(args.campaign, encoding="utf-8") as f:
                data = json.load(f)
            spec = CampaignSpec.from_dict(data["spec"])
        except (OSError, json.JSONDecodeError, KeyError, TypeError) as exc:
            raise ValueError(
                f"--campaign {args.campaign}: not a campaign summary.json ({exc})"
            ) from None
    else:
        spec = CampaignSpec(runs=index + 1, seed=args.seed, vary=tuple(map(parse_vary, args.vary)))
    if not 0 <= index < spec.runs:
        raise ValueError(f"--campaign-run: the campaign has runs 0 to {spec.runs - 1}, not {index}")
    for v in spec.vary:
        check_vary(mission, v)
    prepared = prepare_run(mission, spec, index)
    return prepared.mission, prepared.seed, prepared.config


def run(args: argparse.Namespace) -> int:
    """Simulate and print the summary; exit 0 when completed, 1 when failed, 2 on bad input."""
    from weed_core.sim import run as simulate

    try:
        mission = load_mission(args.mission)
        seed, config = args.seed, None
        if args.campaign_run is not None:
            mission, seed, config = _campaign_run(mission, args)
    except (MissionError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    from weed_core.runlog import McapRecorder  # here: the other commands need no MCAP stack

    recorder = McapRecorder(args.out) if args.out else None
    bar = ProgressBar(not args.quiet)
    try:
        if args.mavlink:
            from weed_core.link.fly import fly

            result = fly(mission, args, seed, config, recorder)
            if result is None:
                return 2
        else:
            result = simulate(mission, seed=seed, config=config, recorder=recorder, progress=bar)
    finally:
        bar.close()
        if recorder is not None:  # after end() this does nothing; after a crash it seals the log
            recorder.close()
    s = result.summary
    if args.json:
        print(json.dumps(s))
    else:
        print(f"{s['status']} ({s['reason']}) after {s['sim_time_s']:.0f} s simulated")
        print(f"  distance {s['distance_m']:.0f} m, waypoints {s['waypoints_reached']}")
        for sw in s["route_switches"]:
            print(f"  t={sw['t_s']:.0f} s route {sw['from']} -> {sw['to']} ({sw['reason']})")
        for tg in s["targets_identified"]:
            print(f"  t={tg['t_s']:.0f} s identified {tg['id']}")
        print(
            f"  peak driver {s['peak_driver_temp_c']:.1f} C, derated {s['derated_time_s']:.0f} s,"
            f" {s['wall_time_s']:.2f} s wall ({s['real_time_factor']}x real time)"
        )
        if args.out:
            print(f"  log: {args.out}")
    return 0 if s["status"] == "completed" else 1
