"""Benchmark the simulator: real-time factor, peak memory and log size of the finale.

Runs the finale (missions/mod-finale.* when present, else a synthetic 2 x 2 km finale with
300 obstacles) at 50 Hz control with every sensor on, on one core, and prints:

- the real-time factor (simulated s per wall s) without a recorder and with a MemoryRecorder;
- with ``weed_core.runlog.McapRecorder`` (when present): its factor and log bytes per
  simulated hour;
- peak resident memory of the process (``resource.getrusage``).

The factor is given per wall second and per CPU second of this process: on a loaded machine
the second is the steadier figure (the load average is printed too).

Targets (issue 4): >= 1000x real time, < 300 MB peak, < 20 MB of log per simulated hour.
Usage: ``python bench/bench_simulator.py [--repeat N] [--profile] [--quick]``; the compiled
hot path runs
unless ``WEED_PURE_PYTHON=1`` is set (the line "build:" says which ran).
"""

from __future__ import annotations

import argparse
import importlib
import os
import resource
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

from finale_synth import finale_mission

from weed_core import _native
from weed_core.mission.model import Mission
from weed_core.sim import run
from weed_core.sim.recorder import MemoryRecorder, NullRecorder, Recorder

ROOT = Path(__file__).resolve().parent.parent


def load_finale() -> tuple[Mission, str]:
    """Return the finale mission and where it came from."""
    for p in sorted((ROOT / "missions").glob("mod-finale*")):
        try:
            formats = importlib.import_module("weed_core.mission.formats")
            return formats.load_mission(p), str(p.relative_to(ROOT))
        except Exception as exc:  # any load problem: fall back to the synthetic finale
            print(f"(could not load {p}: {exc})")
    return finale_mission(), "synthetic finale (bench/finale_synth.py)"


def main() -> int:
    """Run the benchmark and print its figures."""
    ap = argparse.ArgumentParser()
    ap.add_argument("--profile", action="store_true", help="cProfile one run, top 25 by self time")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--repeat", type=int, default=5, help="runs per case (best and median)")
    ap.add_argument(
        "--quick", action="store_true", help="only the run without recorder (A/B of two trees)"
    )
    args = ap.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})  # one core
    mission, source = load_finale()
    print(f"mission: {source}; load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    build = _native.mode()
    print("build:", "compiled (mypyc)" if build == "compiled" else f"plain Python: {build}")
    if args.profile:
        import cProfile
        import pstats

        cProfile.runctx("run(mission, seed=args.seed)", globals(), locals(), "/tmp/sim.prof")
        pstats.Stats("/tmp/sim.prof").sort_stats("tottime").print_stats(25)
        return 0
    recorders: list[tuple[str, Callable[[], Recorder | None]]] = [
        ("no recorder", lambda: None),
        ("NullRecorder", NullRecorder),
        ("MemoryRecorder", MemoryRecorder),
    ]
    for label, make in recorders[:1] if args.quick else recorders:
        # Each case runs --repeat times: the best is the figure least stretched by whatever
        # else the machine does, the median says how steady it was.
        walls, cpus = [], []
        for _ in range(args.repeat):
            rec = make()
            t0, c0 = time.perf_counter(), time.process_time()
            r = run(mission, seed=args.seed, recorder=rec)
            walls.append(time.perf_counter() - t0)
            cpus.append(time.process_time() - c0)
        s = r.summary
        sim = s["sim_time_s"]
        wall, cpu = min(walls), min(cpus)
        print(
            f"{label:15s} {s['status']}/{s['reason']} sim {sim:.0f} s, "
            f"best wall {wall:.2f} s: "
            f"RTF {sim / wall:.0f}x ({wall / r.steps * 1e6:.1f} us/step), "
            f"median {sim / statistics.median(walls):.0f}x, "
            f"per CPU s {sim / cpu:.0f}x (of {args.repeat}); "
            f"switches {len(s['route_switches'])}, targets {len(s['targets_identified'])}, "
            f"peak {s['peak_driver_temp_c']:.1f} C, derated {s['derated_time_s']:.0f} s"
        )
    if args.quick:
        print(f"load average {os.getloadavg()[0]:.1f} after the runs")
        return 0
    # Where the time goes: the robot core's drive step, timed inside one more run. Compiled, the
    # loop calls Robot.step directly (C to C), so patching the class cannot time it.
    if build == "compiled":
        print("split           not measurable by patching in the compiled build: use callgrind")
    else:
        split_robot_core(mission, args.seed)
    report_mcap(mission, args.seed)
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak memory (max RSS): {peak_mb:.0f} MB")
    return 0


def split_robot_core(mission: Mission, seed: int) -> None:
    """Print the robot core's share of a run's CPU time (plain-Python build only)."""
    from weed_core.robot.drive import Robot

    inner = Robot.step
    spent = [0.0]

    def timed(self: Robot, *a: object, **k: object) -> object:
        t = time.process_time()  # CPU time: the machine may be busy with other work
        out = inner(self, *a, **k)  # type: ignore[arg-type]
        spent[0] += time.process_time() - t
        return out

    Robot.step = timed  # type: ignore[method-assign]
    c0 = time.process_time()
    r = run(mission, seed=seed)
    cpu = time.process_time() - c0
    Robot.step = inner  # type: ignore[method-assign]
    print(
        f"split           robot core drive {spent[0] / r.steps * 1e6:.1f} us/step, "
        f"everything else {(cpu - spent[0]) / r.steps * 1e6:.1f} us/step (CPU time)"
    )


def report_mcap(mission: Mission, seed: int) -> None:
    """Print the factor and log size of a run with the MCAP recorder, when there is one."""
    runlog = importlib.import_module("weed_core.runlog")
    if hasattr(runlog, "McapRecorder"):
        with tempfile.TemporaryDirectory() as d:
            path = Path(d) / "finale.mcap"
            t0, c0 = time.perf_counter(), time.process_time()
            r = run(mission, seed=seed, recorder=runlog.McapRecorder(path))
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            size = path.stat().st_size
            sim = r.summary["sim_time_s"]
            print(
                f"McapRecorder    RTF {sim / wall:.0f}x, per CPU s {sim / cpu:.0f}x, "
                f"log {size / 1e6:.2f} MB for {sim:.0f} s: "
                f"{size / 1e6 * 3600 / sim:.1f} MB per simulated hour"
            )
    else:
        print("McapRecorder: not available (weed_core.runlog has no McapRecorder yet)")


if __name__ == "__main__":
    sys.exit(main())
