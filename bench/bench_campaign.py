"""Benchmark campaign throughput: the finale on 1 and 2 local workers, and per-run overhead.

In one benchmark run it times:

- bare runs: ``weed_core.sim.run`` of the finale in this process, no log (the reference);
- a campaign of ``--runs`` runs (seeds S..S+N-1) on the local engine with 1 worker, then 2;

and prints runs/s of each, the 2-worker/1-worker ratio (target >= 1.7x) and the per-run overhead
of the 1-worker campaign against bare runs (spawn, mission transfer, preparing the run, the row
and aggregation; target < 5 %), per simulated second (runs of different seeds differ in length),
by wall time and by CPU time (this process plus its workers: steadier than wall time on a
shared machine). The load average before and after is printed.

Like with like: the bare runs use the campaign's first seeds (S, S+1, ...) and the mission's own
settings, as the campaign's runs do, and one untimed bare run first loads every module and
cache, so the reference is a warm run (a worker's own start-up is overhead of the campaign and
is counted there). Bare runs are simulated in this process, whose numpy thread pools are as the
environment makes them; the workers' are limited to one thread (weed_core.campaign.local).

The steadiest overhead figure splits each campaign's CPU time into what its workers spent inside
``sim.run`` (the bare run's work) and everything else, in the same processes at the same time
(``campaign_probe.py``): comparing with bare runs measured minutes earlier mixes in the shared
machine's drift (CPU seconds per unit of work vary by 20-50 % with the load of the others).

Usage: ``python bench/bench_campaign.py [--runs 200] [--quick]`` (``--quick``: 20 runs). The
compiled hot path runs unless ``WEED_PURE_PYTHON=1`` is set (the line "build:" says which).
"""

from __future__ import annotations

import argparse
import functools
import os
import resource
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

from bench_simulator import load_finale
from campaign_probe import probed, sim_cpu_s

from weed_core import _native
from weed_core.campaign import CampaignSpec, local_engine, run_campaign
from weed_core.sim import run


def _children_cpu_s() -> float:
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def _load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def _campaign(
    mission: object, spec: CampaignSpec, workers: int
) -> tuple[float, float, float, dict]:  # type: ignore[type-arg]
    """Run a campaign; return (wall s, CPU s of this process and its workers, CPU s inside
    ``sim.run``, summary)."""
    with tempfile.TemporaryDirectory() as folder:
        task = functools.partial(probed, folder)
        cpu0, kids0 = time.process_time(), _children_cpu_s()
        t0 = time.perf_counter()
        s = run_campaign(mission, spec, local_engine(workers, task=task))  # type: ignore[arg-type]
        wall = time.perf_counter() - t0
        cpu = time.process_time() - cpu0 + _children_cpu_s() - kids0
        sim = sim_cpu_s(folder)
    return wall, cpu, sim, s


def main() -> int:
    """Run the benchmark and print its figures."""
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=200, help="runs per campaign (default 200)")
    ap.add_argument("--quick", action="store_true", help="20 runs per campaign")
    ap.add_argument("--bare", type=int, default=5, help="bare runs for the reference")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    n = 20 if args.quick else args.runs
    mission, where = load_finale()
    build = _native.mode()
    print(f"mission: {where}; build: {build}; {n} runs per campaign; cpus: {os.cpu_count()}")
    print(f"load average before: {_load()}")

    run(mission, seed=args.seed)  # untimed: imports, caches and allocator warm-up
    walls, cpus, sims = [], [], []
    for i in range(args.bare):
        c0, t0 = time.process_time(), time.perf_counter()
        r = run(mission, seed=args.seed + i)
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
        sims.append(float(r.summary["sim_time_s"]))
    # Runs of different seeds differ in length, so costs are compared per simulated second.
    bare_wall, bare_cpu, bare_sim = sum(walls), sum(cpus), sum(sims)
    print(
        f"bare runs: {statistics.median(walls):.3f} s wall, {statistics.median(cpus):.3f} s CPU"
        f" (median of {args.bare}), {bare_sim / bare_cpu:.0f}x real time per CPU second"
    )

    spec = CampaignSpec(runs=n, seed=args.seed)
    w1, c1, in1, s1 = _campaign(mission, spec, 1)
    print(f"1 worker : {n / w1:.3f} runs/s ({w1:.1f} s wall, {c1:.1f} s CPU), load {_load()}")
    w2, c2, in2, s2 = _campaign(mission, spec, 2)
    print(f"2 workers: {n / w2:.3f} runs/s ({w2:.1f} s wall, {c2:.1f} s CPU), load {_load()}")
    assert s1["rows"] == s2["rows"], "1 and 2 workers gave different rows"
    print(f"ratio 2/1 workers: {w1 / w2:.2f}x (target >= 1.7x)")
    sim1 = sum(row["sim_time_s"] for row in s1["rows"])
    over_wall = (w1 / sim1) / (bare_wall / bare_sim) - 1.0
    over_cpu = (c1 / sim1) / (bare_cpu / bare_sim) - 1.0
    print(
        f"per-run overhead vs bare runs (per simulated second): {over_wall:+.1%} by wall time,"
        f" {over_cpu:+.1%} by CPU time (target < 5 %)"
    )
    # The steadiest figure: everything a campaign spends beyond its simulations, against them,
    # measured in the same processes at the same time (see campaign_probe.py).
    for label, total, inside in (("1 worker", c1, in1), ("2 workers", c2, in2)):
        print(
            f"overhead beyond sim.run, {label}: {total - inside:.2f} s CPU of {total:.1f} s"
            f" = {(total - inside) / inside:+.2%} of the simulations (target < 5 %)"
        )
    per_run_cpu = c1 / n
    bare_run_cpu = bare_cpu / args.bare
    print(
        f"CPU per run: campaign {per_run_cpu:.3f} s (1 worker, all costs),"
        f" bare {bare_run_cpu:.3f} s;"
        f" 2 workers {c2 / n:.3f} s (CPU grows when two processes share the cores)"
    )
    print(f"success rate {s1['success_rate']}, outcomes {s1['outcomes']}")
    print(f"load average after: {_load()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
