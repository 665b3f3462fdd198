"""Benchmark how soon a local campaign stops after a cancel, early in its start-up and later.

For each mission it starts a 100-run campaign on ``--workers`` local workers, sets the cancel
``--at`` seconds after the start (while workers are still starting Python, or running) and prints
how long ``run_campaign`` took to return after it. The target is under a second (issue 11:
"cancel stops the campaign within a second"). Large missions matter: the finale's JSON is 300 kB
and the village's 440 kB, more than a pipe holds, so how the mission reaches a worker that is
still starting decides whether the engine can look at the cancel meanwhile.

Usage: ``python bench/bench_cancel.py [--workers 2] [--at 0.1 0.5 1.5] [MISSION ...]`` (default
missions: qe1 road, finale, qe3 village). The load average is printed: start-up is slower, and
the figure larger, on a loaded machine.
"""

from __future__ import annotations

import argparse
import os
import threading
import time
from pathlib import Path

from weed_core.campaign import CampaignSpec, local_engine, run_campaign
from weed_core.mission.formats import load_mission

MISSIONS = Path(__file__).resolve().parent.parent / "missions"
DEFAULT = ["mod-qe1-road", "mod-finale", "mod-qe3-village"]


def cancel_latency(mission_path: Path, workers: int, at_s: float) -> tuple[float, int]:
    """Cancel a campaign ``at_s`` after its start; return seconds until it returned, and runs."""
    mission = load_mission(mission_path)
    cancel = threading.Event()
    marks: list[float] = []

    def later() -> None:
        time.sleep(at_s)
        marks.append(time.monotonic())
        cancel.set()

    threading.Thread(target=later, daemon=True).start()
    s = run_campaign(mission, CampaignSpec(runs=100, seed=0), local_engine(workers), cancel=cancel)
    return time.monotonic() - marks[0], int(s["runs"])


def main() -> None:
    """Print the cancel latency per mission and instant."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("missions", nargs="*", default=DEFAULT, help="names in missions/ or paths")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--at", type=float, nargs="+", default=[0.1, 0.5, 1.5], help="cancel, s")
    args = p.parse_args()
    print(f"load average before: {os.getloadavg()[0]:.2f}")
    worst = 0.0
    for name in args.missions:
        path = Path(name) if Path(name).exists() else MISSIONS / f"{name}.mission.json"
        size_kb = path.stat().st_size / 1000
        for at in args.at:
            seconds, runs = cancel_latency(path, args.workers, at)
            worst = max(worst, seconds)
            print(
                f"{path.name} ({size_kb:.0f} kB), {args.workers} workers: cancel at {at:.1f} s "
                f"-> returned {seconds:.2f} s later ({runs} runs finished)",
                flush=True,
            )
    print(f"worst {worst:.2f} s (target < 1 s); load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
