"""What runs inside a simulation worker process.

The pool's initializer hands each worker the progress queue and the shared cancel flags, so a
job only carries its own spec. A task is any importable ``fn(spec, progress, cancel) -> dict``;
the default task simulates a mission and writes its MCAP log.
"""

from __future__ import annotations

import contextlib
import importlib
import os
import time
from collections.abc import Callable
from multiprocessing.queues import Queue
from multiprocessing.sharedctypes import SynchronizedArray
from pathlib import Path
from typing import Any

from app.orphans import exit_with_parent

ProgressFn = Callable[[float, float], None]

_queue: Queue[tuple[Any, ...]] | None = None
_flags: SynchronizedArray[Any] | None = None
_parent_pid: int | None = None

WORKER_NICE = 10  # added to the workers' niceness (POSIX); the web process keeps its own

# Progress is relayed at most this often per run: the browser needs a few updates a second.
PROGRESS_INTERVAL_S = 0.2


def init_worker(queue: Queue[tuple[Any, ...]], flags: SynchronizedArray[Any]) -> None:
    """Pool initializer: keep the relay queue and the cancel flags."""
    global _queue, _flags, _parent_pid
    _queue, _flags, _parent_pid = queue, flags, os.getppid()
    # Simulations are batch work: let the scheduler favour the web process, so the API stays
    # quick while every core simulates.
    with contextlib.suppress(OSError, AttributeError):
        os.nice(WORKER_NICE)
    exit_with_parent()  # no simulation outlives a killed service
    # Every worker imports the simulator as it starts: the warm_up jobs the runner submits
    # (which make the pool start its processes) may all be taken by the first worker up,
    # leaving another to import it during somebody's first run. A failure is left to the
    # run, which reports it: here it would break the whole pool.
    with contextlib.suppress(Exception):
        warm_up()


def warm_up() -> bool:
    """Import the simulator ahead of the first run so it does not pay the import time."""
    for name in ("weed_core.sim", "weed_core.runlog"):
        importlib.import_module(name)  # both ship with the app: a failure here is a real error
    return True


class CancelFlag:
    """True once the service asked this job to stop; usable as a callable or like an Event."""

    def __init__(self, slot: int) -> None:
        self.slot = slot

    def is_set(self) -> bool:
        """Whether a cancel was requested, or the service died and nobody waits for the run."""
        if _parent_pid is not None and os.getppid() != _parent_pid:
            return True
        return _flags is not None and bool(_flags[self.slot])

    def __call__(self) -> bool:
        return self.is_set()

    def __bool__(self) -> bool:
        return self.is_set()


def execute(task: str, run_id: str, slot: int, spec: dict[str, Any]) -> dict[str, Any]:
    """Run one job: resolve the task, relay its progress, return its summary."""
    module_name, _, fn_name = task.partition(":")
    fn = getattr(importlib.import_module(module_name), fn_name)
    last = 0.0

    def progress(fraction: float, sim_time_s: float = 0.0) -> None:
        nonlocal last
        now = time.monotonic()
        if _queue is not None and (now - last >= PROGRESS_INTERVAL_S or fraction >= 1.0):
            last = now
            _queue.put(("progress", run_id, float(fraction), float(sim_time_s)))

    if _queue is not None:
        _queue.put(("started", run_id, time.time()))
    summary: dict[str, Any] = fn(spec, progress, CancelFlag(slot))
    return summary


def simulate(spec: dict[str, Any], progress: ProgressFn, cancel: CancelFlag) -> dict[str, Any]:
    """Simulate ``spec["mission"]`` with ``spec["seed"]``, logging to ``spec["log_path"]``."""
    from weed_core.mission import Mission
    from weed_core.runlog import McapRecorder
    from weed_core.sim import run

    mission = Mission.model_validate(spec["mission"])
    seed, config = int(spec["seed"]), None
    if "campaign" in spec:
        # "Replay this run" of a campaign: the same mission, robot config, world and seed as
        # run i had in its campaign, this time with the log.
        mission, config, seed = campaign_run(mission, spec["campaign"])
    log_path = Path(spec["log_path"])
    log_path.parent.mkdir(parents=True, exist_ok=True)

    def on_progress(fraction: float, sim_time_s: float) -> None:
        progress(min(max(fraction, 0.0), 1.0), sim_time_s)

    recorder = McapRecorder(log_path)
    try:
        # run() applies the mission's robot overrides to the default config itself.
        result = run(
            mission,
            seed=seed,
            config=config,
            recorder=recorder,
            progress=on_progress,
            cancel=cancel,
        )
    finally:
        recorder.close()
    return dict(result.summary)


def campaign_run(mission: Any, campaign: dict[str, Any]) -> tuple[Any, Any, int]:
    """The (mission, robot config, seed) of run ``campaign["index"]`` of a stored campaign."""
    from weed_core.campaign import CampaignSpec, parse_vary, prepare_run

    spec = CampaignSpec(
        runs=int(campaign["runs"]),
        seed=int(campaign["seed"]),
        vary=tuple(parse_vary(text) for text in campaign["vary"]),
    )
    prepared = prepare_run(mission, spec, int(campaign["index"]))
    return prepared.mission, prepared.config, int(prepared.seed)
