"""Benchmark the run log: write cost per simulated second, bytes per hour, read times, memory.

Usage: python bench/bench_runlog.py [--hours H] [--repeat N] [--finale]

``--finale`` measures the finale (seed 1) of the real simulator instead: the run with and
without the log attached (the ratio the web app pays), then the log's size, write and read cost.

Times are process CPU seconds (``time.process_time``), not wall time: the machine is shared.

The samples of a synthetic run (the simulator's rates: state 10 Hz, GPS 4 Hz, compass 10 Hz, one
sonar ranging per 65 ms, camera frames and events) are generated first, so only the recorder is
timed. Targets (the simulator's): under 20 MB of log per simulated hour, and logging a small
share of the 1 ms per simulated second that 1000x real time allows.
"""

from __future__ import annotations

import argparse
import gc
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from weed_core.runlog import McapRecorder, read_run
from weed_core.runlog import topics as tp
from weed_core.runlog.synthetic import synthetic_run
from weed_core.sim.recorder import MemoryRecorder

# In a fresh process: VmHWM (peak resident set) after imports and after the read, and the
# tracemalloc peak of the read itself (numpy reports its buffers to tracemalloc).
READER_MEMORY = """
import sys, tracemalloc
import numpy
from weed_core.runlog import read_run

def hwm_kib():
    for line in open("/proc/self/status"):
        if line.startswith("VmHWM:"):
            return int(line.split()[1])
    return 0

before = hwm_kib()
tracemalloc.start()
run = read_run(sys.argv[1])
peak = tracemalloc.get_traced_memory()[1]
tracemalloc.stop()
after = hwm_kib()
arrays = sum(v.nbytes for v in vars(run).values() if isinstance(v, numpy.ndarray))
print(before, after, peak, arrays)
"""


# Protobuf was measured here too before it was deleted (docs/runlog.md has the figures).
ENCODINGS: list[tuple[str, dict[str, Any]]] = [
    ("json", {}),
    ("json, compression inline", {"background": False}),
]


def calls_in_time_order(
    mem: MemoryRecorder, rec: McapRecorder
) -> list[tuple[Callable[[Any], None], Any]]:
    """Return the recorder calls of a recorded run, merged in time order."""
    streams: list[tuple[float, int, Callable[[Any], None], Any]] = []
    for order, (fn, items) in enumerate(
        [
            (rec.state, mem.states),
            (rec.gps, mem.fixes),
            (rec.compass, mem.compasses),
            (rec.sonar, mem.sonars),
            (rec.camera, mem.frames),
            (rec.event, mem.events),
        ]
    ):
        streams.extend((s.t_s, order, fn, s) for s in items)
    streams.sort(key=lambda x: (x[0], x[1]))
    return [(fn, s) for _, _, fn, s in streams]


def time_write(mem: MemoryRecorder, path: Path, **options: Any) -> tuple[float, float, int]:
    """Write the recorded run to ``path``; return (caller's CPU s, process CPU s, calls).

    The caller's CPU time (``thread_time``) is what the simulator waits for; the process CPU
    time adds the chunk-compression thread, which runs on another core when there is one.
    """
    rec = McapRecorder(path, **options)
    assert mem.header is not None
    rec.begin(mem.header)
    calls = calls_in_time_order(mem, rec)
    gc.collect()
    t0, p0 = time.thread_time(), time.process_time()
    for fn, sample in calls:
        fn(sample)
    rec.end(mem.summary or {})
    return time.thread_time() - t0, time.process_time() - p0, len(calls)


def cpu_of(fn: Callable[[], Any], repeat: int) -> tuple[float, float]:
    """Return the best (thread CPU s, process CPU s) of ``repeat`` calls of ``fn``."""
    best_thread, best_proc = float("inf"), float("inf")
    for _ in range(repeat):
        gc.collect()
        t0, p0 = time.thread_time(), time.process_time()
        fn()
        best_thread = min(best_thread, time.thread_time() - t0)
        best_proc = min(best_proc, time.process_time() - p0)
    return best_thread, best_proc


def finale(repeat: int) -> None:
    """Print the finale's figures: run with and without the log, and the log itself."""
    sys.path.insert(0, str(Path(__file__).parent))
    from bench_simulator import load_finale

    from weed_core import _native
    from weed_core.sim import run

    mission, source = load_finale()
    print(f"finale: {source}, seed 1, build: {_native.mode()}")
    print(f"load average {os.getloadavg()[0]:.1f}")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "finale.mcap"
        sim_s = float(run(mission, seed=1).summary["sim_time_s"])
        bare = cpu_of(lambda: run(mission, seed=1), repeat)
        logged = cpu_of(lambda: run(mission, seed=1, recorder=McapRecorder(path)), repeat)
        print(
            f"run without log: {sim_s / bare[1]:.0f}x real time per CPU s ({bare[1]:.2f} s); "
            f"with McapRecorder: {sim_s / logged[1]:.0f}x ({logged[1]:.2f} s process CPU, "
            f"{logged[0]:.2f} s on the simulating thread); "
            f"ratio {logged[1] / bare[1]:.2f} (thread only {logged[0] / bare[1]:.2f})"
        )
        print(f"  log {path.stat().st_size / 1e6:.2f} MB for {sim_s:.0f} simulated s")
        print(f"load average {os.getloadavg()[0]:.1f}")
        mem = MemoryRecorder()
        run(mission, seed=1, recorder=mem)
        replay = {tp.POSE, tp.MODULES, tp.STATUS, tp.CAMERA, tp.EVENTS}
        for label, options in ENCODINGS:
            writes = [time_write(mem, path, **options) for _ in range(repeat)]
            caller, proc = min(w[0] for w in writes), min(w[1] for w in writes)
            full = cpu_of(lambda: read_run(path), repeat)[1]
            some = cpu_of(lambda: read_run(path, topics=replay), repeat)[1]
            print(
                f"{label}: {path.stat().st_size / 1e6:.2f} MB; write {caller:.2f} s caller CPU "
                f"({proc:.2f} s with the compression thread); read_run {full:.2f} s, "
                f"replay's five topics {some:.2f} s (CPU, best of {repeat})"
            )
        print(f"load average {os.getloadavg()[0]:.1f}")


def main() -> None:
    """Print the figures."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--hours", type=float, default=1.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--finale", action="store_true", help="the finale of the real simulator")
    args = ap.parse_args()
    if args.finale:
        finale(args.repeat)
        return
    sim_s = 3600.0 * args.hours

    mem = MemoryRecorder()
    t0 = time.perf_counter()
    synthetic_run(mem, sim_s)
    print(f"generated {sim_s:.0f} simulated s of samples in {time.perf_counter() - t0:.1f} s")
    per_s = {
        "state": len(mem.states) / sim_s,
        "gps": len(mem.fixes) / sim_s,
        "compass": len(mem.compasses) / sim_s,
        "sonar": len(mem.sonars) / sim_s,
    }
    print("rates per simulated s: " + ", ".join(f"{k} {v:.2f}" for k, v in per_s.items()))

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "hour.mcap"
        variants = [
            ("json (default)", {}),
            ("json, compression inline", {"background": False}),
        ]
        for label, options in reversed(variants):  # the default last: it is read below
            best, best_proc, calls = float("inf"), float("inf"), 0
            for _ in range(args.repeat):
                dt, dp, calls = time_write(mem, path, **options)
                best, best_proc = min(best, dt), min(best_proc, dp)
            size = path.stat().st_size
            us = best / sim_s * 1e6
            print(f"write, {label}: {calls} recorder calls, best of {args.repeat}")
            print(
                f"  caller CPU {best:.3f} s: {calls / best:,.0f} samples/s, "
                f"{best / calls * 1e6:.2f} us per call, {us:.1f} us per simulated second "
                f"= {us / 50:.2f} us per 50 Hz control step"
            )
            print(
                f"  = {us / 10:.1f} % of the 1000 us per simulated second that 1000x real time "
                f"allows (logging alone: {1e6 / us:,.0f}x); process CPU incl. the compression "
                f"thread {best_proc / sim_s * 1e6:.1f} us per simulated second"
            )
            print(f"  size {size / 1e6 / args.hours:.2f} MB per simulated hour")

        full = []
        for _ in range(args.repeat):
            t0 = time.process_time()
            run = read_run(path)
            full.append(time.process_time() - t0)
        print(
            f"read_run full: {min(full):.2f} s for {len(run.t_s)} states "
            f"(best of {args.repeat}, median {statistics.median(full):.2f} s)"
        )
        replay = {tp.POSE, tp.MODULES, tp.STATUS, tp.CAMERA, tp.EVENTS}
        some = []
        for _ in range(args.repeat):
            t0 = time.process_time()
            read_run(path, topics=replay)
            some.append(time.process_time() - t0)
        print(
            f"read_run, the replay's five topics: {min(some):.2f} s "
            f"(best of {args.repeat}, median {statistics.median(some):.2f} s)"
        )
        mid = sim_s / 2
        times = []
        for _ in range(5):
            t0 = time.process_time()
            part = read_run(path, mid, mid + 10.0)
            times.append(time.process_time() - t0)
        print(f"read_run 10 s window: {min(times) * 1e3:.1f} ms ({len(part.t_s)} states)")
        out = subprocess.run(
            [sys.executable, "-c", READER_MEMORY, str(path)],
            capture_output=True,
            text=True,
            check=True,
            env={**os.environ},
        ).stdout.split()
        before, after, peak, arrays = (int(x) for x in out)
        print(
            f"reader peak RSS: {after / 1024:.0f} MB (after imports {before / 1024:.0f} MB); "
            f"traced peak of the read {peak / 1e6:.1f} MB; RunData arrays {arrays / 1e6:.1f} MB"
        )


if __name__ == "__main__":
    main()
