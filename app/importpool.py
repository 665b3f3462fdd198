"""Imports (logs, bags, tile packs) in processes of their own, each under CPU and memory caps.

Imports used to run on asyncio's default thread pool, beside mission saves and run
bookkeeping: during seven slow bag imports a save waited 108.7 s (0.01 s alone), and a
library that held the GIL (``rosbags`` generating a class for a 60,000-field definition)
stopped ``/api/health`` for minutes. Now each import runs in a fresh worker process forked
from a forkserver that has the readers imported already (a fork costs milliseconds, a spawn
0.5-1 s here), one process per import (``max_tasks_per_child=1``), so:

- the event loop and the default thread pool never run import code: saves never wait behind
  imports, and at most ``import_workers`` imports run at once (``import_waiting`` more may wait;
  beyond that 503 with ``Retry-After``);
- each import has a CPU cap (``RLIMIT_CPU``: at the soft limit the worker raises, and the
  upload is refused naming the limit; the kernel kills it a few seconds later if the raise
  cannot happen) and an address-space cap (``RLIMIT_AS`` above what the worker held at
  start: allocations past it raise MemoryError);
- whatever an import allocated is given back to the system when its process ends;
- an import worker runs at niceness 10, so the server's own threads get the CPU first.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import resource
import signal
from pathlib import Path
from types import FrameType

from app.errors import ApiError
from app.orphans import exit_with_process, server_identity
from app.parsepool import ParsePool

GRACE_S = 5  # CPU seconds between the soft limit's signal and the kernel's SIGKILL
NICE = 10  # scheduling niceness of an import worker (the server runs at 0)
# Imported once in the forkserver, so that a forked worker starts with them ready (each
# import gets a fresh process: without this, every import would import rosbags, Pillow...).
PRELOAD = [
    "app.importtasks",
    "app.tilepack_mbtiles",
    "app.tilepack_pmtiles",
    "app.replay.pictures",
    "weed_core.runlog.foreign.sources",
    "weed_core.runlog.reader",
    "mcap_ros2.decoder",
    "rosbags.highlevel",
    "PIL.Image",
    "PIL.PngImagePlugin",
    "PIL.JpegImagePlugin",
]


class ImportCpuLimitError(Exception):
    """An import used its CPU seconds; the message is the one shown to the uploader."""


def _vm_size() -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmSize:"):
            return int(line.split()[1]) * 1024
    return 0


_limits = {"cpu_s": 0, "raised": 0}


def _on_cpu_limit(signum: int, frame: FrameType | None) -> None:
    # The kernel repeats the signal every second past the soft limit: raise once, and let the
    # refusal's clean-up run (the hard limit ends the process if it does not finish).
    if _limits["raised"]:
        return
    _limits["raised"] = 1
    raise ImportCpuLimitError(
        f"reading it took more than {_limits['cpu_s']} CPU seconds, the limit of an import "
        "(WEED_IMPORT_CPU_S)"
    )


def limit_worker(cpu_s: int, memory_bytes: int, server: tuple[int, float]) -> None:
    """Set this (new) worker's CPU and memory caps; the pool's ``initializer``."""
    exit_with_process(*server)  # its parent is the forkserver, which outlives nothing itself
    # Below the server in the scheduler's eyes: on a busy machine the event loop (health,
    # saves) gets the CPU first; imports take what is left.
    os.nice(NICE)
    _limits["cpu_s"] = cpu_s
    signal.signal(signal.SIGXCPU, _on_cpu_limit)
    usage = resource.getrusage(resource.RUSAGE_SELF)
    soft = int(usage.ru_utime + usage.ru_stime) + cpu_s
    resource.setrlimit(resource.RLIMIT_CPU, (soft, soft + GRACE_S))
    if memory_bytes > 0 and (vm := _vm_size()) > 0:
        # Address space, not resident memory: the only cap the kernel enforces per process;
        # what the worker mapped at start (libraries, thread stacks) is not counted against it.
        resource.setrlimit(resource.RLIMIT_AS, (vm + memory_bytes, vm + memory_bytes))


def _ready() -> bool:
    return True


class ImportPool(ParsePool):
    """Worker processes for imports: one fresh process per import, under the caps."""

    def __init__(self, workers: int, waiting: int, cpu_s: int, memory_bytes: int) -> None:
        ctx = mp.get_context("forkserver")
        ctx.set_forkserver_preload(PRELOAD)
        self.cpu_s, self.memory_bytes = cpu_s, memory_bytes
        super().__init__(
            workers,
            waiting,
            context=ctx,
            max_tasks_per_child=1,
            initializer=limit_worker,
            initargs=(cpu_s, memory_bytes, server_identity()),
        )

    def warm(self) -> None:
        """Start the forkserver (it imports the readers) now instead of at the first upload."""
        self._pool.submit(_ready)

    def broken(self) -> ApiError:
        """A worker was killed: past the hard CPU limit, or by the kernel for memory."""
        return ApiError(
            422,
            f"the upload was stopped while it was read: an import may use {self.cpu_s} CPU "
            f"seconds and {self.memory_bytes // 1024**2} MiB (WEED_IMPORT_CPU_S, "
            "WEED_IMPORT_MEMORY_BYTES)",
        )
