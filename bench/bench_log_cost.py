"""Benchmark what the MCAP log costs a run: the finale bare, with NullRecorder and McapRecorder.

The cases alternate within one process (``--repeat`` rounds), so drift of a shared machine's
load falls on all of them alike, and the best CPU time of each case is printed with its ratio to
the bare run (issue 11's target for the log: at most 2x). ``McapRecorder`` runs with chunk
compression inline (the default), in a worker thread, at zstd level 3 (zstd's own default;
ours is 1) and uncompressed, to show what compression adds; the log goes to memory, not disk.

Usage: ``python bench/bench_log_cost.py [--repeat 3]``; the compiled build runs unless
``WEED_PURE_PYTHON=1`` is set.
"""

from __future__ import annotations

import argparse
import io
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_simulator import load_finale

from weed_core import _native
from weed_core.runlog import McapRecorder
from weed_core.sim import run
from weed_core.sim.recorder import NullRecorder, Recorder


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="rounds over all cases (best of)")
    args = ap.parse_args()
    mission, path = load_finale()
    cases: dict[str, Callable[[], Recorder | None]] = {
        "bare": lambda: None,
        "NullRecorder": NullRecorder,
        "McapRecorder": lambda: McapRecorder(io.BytesIO()),
        "  zstd in thread": lambda: McapRecorder(io.BytesIO(), background=True),
        "  zstd level 3": lambda: McapRecorder(io.BytesIO(), zstd_level=3),
        "  uncompressed": lambda: McapRecorder(io.BytesIO(), compression="none"),
    }
    print(f"mission: {path}; build: {_native.mode()}; load average {os.getloadavg()[0]:.1f}")
    run(mission, seed=1)  # loads every module and cache first
    cpu = {k: float("inf") for k in cases}
    wall = dict(cpu)
    for _ in range(args.repeat):
        for name, make in cases.items():
            rec = make()
            c0, w0 = time.process_time(), time.perf_counter()
            run(mission, seed=1, recorder=rec)
            cpu[name] = min(cpu[name], time.process_time() - c0)
            wall[name] = min(wall[name], time.perf_counter() - w0)
    for name in cases:
        print(
            f"{name:15s} CPU {cpu[name]:.3f} s  x{cpu[name] / cpu['bare']:.2f}   "
            f"wall {wall[name]:.3f} s  x{wall[name] / wall['bare']:.2f}"
        )
    print(f"load average after: {os.getloadavg()[0]:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
