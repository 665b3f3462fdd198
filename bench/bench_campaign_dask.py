"""Benchmark the Dask engine: a campaign's wall time on a LocalCluster, and runs in flight.

Starts a ``distributed.LocalCluster`` of ``--workers`` processes with ``--threads`` threads each,
runs one untimed campaign of one run per thread (the workers import the simulator and load
their caches), then times a campaign of ``--runs`` runs of ``--mission``. Each run records when
it started and ended (``time.monotonic``, one clock for every process of the machine), from
which the bench prints the most runs that were in flight at once: with the engine's own
placement it must reach workers x threads, or the cluster idles.

Usage: ``python bench/bench_campaign_dask.py [--runs 40] [--workers 2] [--threads 1]
[--mission missions/mod-qe1-road.mission.json]``. Prints the load average before and after:
figures on a shared machine are noisy.
"""

from __future__ import annotations

import argparse
import functools
import os
import sys
import tempfile
import time
from pathlib import Path

import distributed

from weed_core.campaign import CampaignSpec, RunRow, dask_engine, run_campaign, simulate_run
from weed_core.mission import Mission

ROOT = Path(__file__).resolve().parents[1]


def timed_run(folder: str, mission_json: str, spec: CampaignSpec, index: int) -> RunRow:
    """Simulate run ``index`` and leave a file saying when it started and ended."""
    t0 = time.monotonic()
    row = simulate_run(mission_json, spec, index)
    Path(folder, f"{index}-{os.getpid()}").write_text(f"{t0!r} {time.monotonic()!r}")
    return row


def peak_in_flight(folder: str) -> int:
    """The most runs whose [start, end] intervals overlap at one instant."""
    events: list[tuple[float, int]] = []
    for p in Path(folder).iterdir():
        start, end = (float(x) for x in p.read_text().split())
        events += [(start, 1), (end, -1)]
    peak = now = 0
    for _, step in sorted(events):  # an end sorts before a start at the same instant
        now += step
        peak = max(peak, now)
    return peak


def _load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def main() -> int:
    """Run the benchmark and print its figures."""
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=40, help="runs of the timed campaign")
    ap.add_argument("--workers", type=int, default=2, help="Dask worker processes")
    ap.add_argument("--threads", type=int, default=1, help="threads per worker")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--mission", type=Path, default=ROOT / "missions" / "mod-qe1-road.mission.json")
    args = ap.parse_args()
    mission = Mission.model_validate_json(args.mission.read_text())
    slots = args.workers * args.threads
    print(
        f"mission: {args.mission.name}; {args.workers} workers x {args.threads} threads;"
        f" {args.runs} runs; load average before: {_load()}"
    )
    with distributed.LocalCluster(
        n_workers=args.workers,
        threads_per_worker=args.threads,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
        silence_logs=40,
    ) as cluster:
        address = str(cluster.scheduler_address)
        with tempfile.TemporaryDirectory() as warm:
            task = functools.partial(timed_run, warm)
            run_campaign(
                mission, CampaignSpec(runs=slots, seed=10_000), dask_engine(address, task=task)
            )
        with tempfile.TemporaryDirectory() as folder:
            task = functools.partial(timed_run, folder)
            t0 = time.perf_counter()
            s = run_campaign(
                mission,
                CampaignSpec(runs=args.runs, seed=args.seed),
                dask_engine(address, task=task),
            )
            wall = time.perf_counter() - t0
            peak = peak_in_flight(folder)
    errors = sum(1 for r in s["rows"] if r["status"] == "error")
    print(f"wall {wall:.2f} s, {args.runs / wall:.2f} runs/s, {errors} error rows")
    print(f"most runs in flight at once: {peak} (slots: {slots})")
    print(f"outcomes {s['outcomes']}; load average after: {_load()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
