"""The local engine: a pool of worker processes on this machine, one run in flight per worker.

A process pool from the standard library will not do: ``concurrent.futures`` breaks the whole
pool when one worker dies and ``multiprocessing.Pool`` never reports the lost task. So each
worker here has its own pipe; the parent knows which run each worker holds, notices a death
through the process sentinel, retries that run once on a fresh worker and then reports it as an
``error`` row (:mod:`weed_core.campaign.retry` keeps that count for both engines). With one run
per worker, the run of a worker that died is the one that killed it: the rule the Dask engine
reaches from the scheduler's record of what each dead worker held
(:mod:`weed_core.campaign.placement`).

The mission crosses to a worker once, when it starts, never per run: down its pipe, from a
thread, so a cancel is seen while workers are still starting (a process's own start-up
arguments would be written before ``start`` returns, and the finale's 300 kB wait there for
the worker to read them).

A worker is started with the BLAS/OpenMP thread pools of numpy limited to one thread: the
simulator's matrices are tiny, and K workers each starting a pool per core would oversubscribe
the CPUs the pool exists to fill (the variables must be set before numpy loads, so they travel
in the environment of the spawned process).
"""

from __future__ import annotations

import contextlib
import gc
import multiprocessing as mp
import os
import signal
import threading
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from multiprocessing import resource_tracker
from multiprocessing.connection import Connection, wait
from multiprocessing.process import BaseProcess
from typing import Any

from weed_core.campaign.retry import Attempts
from weed_core.campaign.run import RunRow, error_row, simulate_run
from weed_core.campaign.spec import CampaignSpec

Task = Callable[[str, CampaignSpec, int], RunRow]

POLL_S = 0.1  # how often cancel is checked while runs are in flight, s
# Thread pools a worker's numpy may start (OpenBLAS, OpenMP, MKL, Apple's Accelerate).
ONE_THREAD = {
    "OPENBLAS_NUM_THREADS": "1",
    "OMP_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "VECLIB_MAXIMUM_THREADS": "1",
}
_environ_lock = threading.Lock()


@contextlib.contextmanager
def _one_thread_pools() -> Iterator[None]:
    """Set the pool variables to one thread while a worker is spawned, then put them back."""
    with _environ_lock:
        saved = {k: os.environ.get(k) for k in ONE_THREAD}
        os.environ.update(ONE_THREAD)
        try:
            yield
        finally:
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v


@contextlib.contextmanager
def _sigint_blocked() -> Iterator[None]:
    """Block SIGINT in this thread while a worker is spawned: the worker inherits the mask.

    Ctrl-C on a terminal reaches the whole process group, and a spawned worker spends its first
    second (more on a loaded machine) starting Python and importing numpy before
    :func:`_serve` can ignore SIGINT: without the mask it dies there of KeyboardInterrupt, with
    a traceback, and counts as lost. The signal mask survives fork and exec, so the worker
    ignores Ctrl-C from its first instruction (the standard library's resource tracker is
    started the same way). This thread's SIGINT meanwhile goes to another thread or waits.
    """
    mask = getattr(signal, "pthread_sigmask", None)
    if mask is None:  # not POSIX: no process groups to fear
        yield
        return
    old = mask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        if signal.SIGINT not in old:
            mask(signal.SIG_UNBLOCK, {signal.SIGINT})


def _hand_over(conn: Connection, mission: tuple[str, CampaignSpec], index: int) -> None:
    """Send a new worker its mission and first run (run in a thread: the mission fills the pipe)."""
    # A worker that died meanwhile breaks the pipe: the engine's loop sees the death itself.
    with contextlib.suppress(OSError):
        conn.send(mission)
        conn.send(index)


def _serve(conn: Connection, task: Task, nice: int) -> None:
    """Worker main: take the mission, then answer each run index with its row until told to stop."""
    # Ctrl-C on a terminal reaches the whole process group: the parent decides (it cancels and
    # stops the workers), a worker must not die of it mid-run and be counted as lost. It came
    # with SIGINT blocked (_sigint_blocked); ignored now, it can be unblocked.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    if nice:
        with contextlib.suppress(OSError, AttributeError):
            os.nice(nice)
    try:
        mission_json, spec = conn.recv()
    except (EOFError, OSError):  # the parent is gone
        return
    frozen = False
    while True:
        try:
            index = conn.recv()
        except (EOFError, OSError):  # the parent is gone
            return
        if index is None:
            return
        try:
            row = task(mission_json, spec, index)
        except Exception as exc:  # a task other than simulate_run may raise
            row = error_row(spec, index, f"{type(exc).__name__}: {exc}"[:500])
        try:
            conn.send(row)
        except (BrokenPipeError, OSError):
            return
        if not frozen:
            # After the first run every module, the parsed mission and the caches are loaded:
            # moved out of the collector's sight, later full collections do not walk them.
            gc.collect()
            gc.freeze()
            frozen = True


@dataclass
class _Worker:
    proc: BaseProcess
    conn: Connection
    index: int | None = None  # the run in flight
    handoff: threading.Thread | None = None  # sends the mission and the first run

    def close(self) -> None:
        """Close the pipe, once the hand-over thread no longer writes to it."""
        if self.handoff is not None:
            self.handoff.join(2.0)  # the worker is dead or done reading: this is quick
            if self.handoff.is_alive():
                return  # never close a descriptor a thread still writes to: it could be reused
        self.conn.close()


@dataclass
class LocalEngine:
    """Runs a campaign on ``workers`` local processes (default: the CPU count)."""

    workers: int | None = None
    task: Task = simulate_run
    nice: int = 0  # added to the workers' niceness, so a web app stays responsive
    start_method: str = "spawn"  # fork is unsafe in a threaded parent such as the web app
    name: str = field(default="local", init=False)

    @property
    def size(self) -> int:
        """The number of worker processes."""
        if self.workers:
            return max(1, self.workers)
        try:  # the CPUs this process may use (a container's or taskset's share), not the host's
            return max(1, len(os.sched_getaffinity(0)))
        except AttributeError:  # not on Linux
            return max(1, os.cpu_count() or 1)

    def map_runs(
        self,
        mission_json: str,
        spec: CampaignSpec,
        indices: Sequence[int],
        cancel: threading.Event | None = None,
    ) -> Iterator[RunRow]:
        """Yield the rows of the given runs as they finish (in any order)."""
        todo = Attempts(indices)
        if not todo:
            return
        ctx: Any = mp.get_context(self.start_method)
        pool: list[_Worker] = []

        def spawn() -> None:
            """Start a worker on the next run, in the pool before a KeyboardInterrupt can land."""
            index = todo.take()
            parent, child = ctx.Pipe()
            proc = ctx.Process(
                target=_serve,
                args=(child, self.task, self.nice),
                name="weed-campaign-worker",
                daemon=True,
            )
            if self.start_method != "fork":
                # The first spawn also starts the standard library's resource tracker, and that
                # unblocks SIGINT in this thread: started first, it cannot undo the mask below.
                resource_tracker.ensure_running()
            with _one_thread_pools(), _sigint_blocked():
                proc.start()
                child.close()  # so the worker's death closes the pipe for us
                w = _Worker(proc, parent, index)
                pool.append(w)
            # The mission (hundreds of kB for the finale) fills the pipe until the worker has
            # started Python and reads it. Sent from a thread, it holds up neither this loop,
            # which keeps watching cancel, nor the next worker's start: they start side by side.
            w.handoff = threading.Thread(
                target=_hand_over,
                args=(parent, (mission_json, spec), index),
                name="weed-campaign-handoff",
                daemon=True,
            )
            w.handoff.start()

        def feed(w: _Worker) -> None:
            if todo:
                w.index = todo.take()
                # A worker that died while idle breaks the pipe: the run then counts as in
                # flight on a dead worker, which the loop below notices and retries.
                with contextlib.suppress(OSError):
                    w.conn.send(w.index)

        try:
            for _ in range(min(self.size, len(todo.todo))):
                spawn()
            while any(w.index is not None for w in pool):
                if cancel is not None and cancel.is_set():
                    return
                busy = [w for w in pool if w.index is not None]
                ready = wait([w.conn for w in busy] + [w.proc.sentinel for w in busy], POLL_S)
                for w in list(busy):
                    if w.conn in ready:
                        try:
                            row: RunRow = w.conn.recv()
                        except (EOFError, OSError):
                            row = None  # type: ignore[assignment]
                        if row is not None:
                            todo.done(row.index)
                            w.index = None
                            yield row
                            feed(w)
                            continue
                    if w.proc.sentinel in ready or not w.proc.is_alive():
                        lost = w.index
                        w.proc.join(1.0)
                        code = w.proc.exitcode
                        w.close()
                        pool.remove(w)
                        if lost is not None and not todo.lost(lost):
                            todo.done(lost)
                            msg = f"worker died twice running this run (exit code {code})"
                            yield error_row(spec, lost, msg)
                        if todo:
                            spawn()
        finally:
            _shutdown(pool)


def _shutdown(pool: list[_Worker]) -> None:
    """Stop the workers: idle ones are asked, busy ones (a cancel) are killed at once."""
    for w in pool:
        if w.index is None and w.proc.is_alive():
            with contextlib.suppress(OSError):
                w.conn.send(None)
        else:
            w.proc.kill()
    for w in pool:
        w.proc.join(2.0)
        if w.proc.is_alive():
            w.proc.kill()
            w.proc.join(1.0)
        w.close()


def local_engine(
    workers: int | None = None, *, task: Task = simulate_run, nice: int = 0
) -> LocalEngine:
    """Return the local process-pool engine with ``workers`` processes (default: CPU count).

    ``task`` replaces :func:`simulate_run` (tests use it to make a worker die); ``nice`` is
    added to the workers' niceness.
    """
    return LocalEngine(workers, task=task, nice=nice)
