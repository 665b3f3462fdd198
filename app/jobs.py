"""Simulation jobs: a process pool behind a bounded queue, with progress relayed to watchers.

The event loop only submits, relays and records: simulations run in worker processes. Workers
put progress messages on one multiprocessing queue; a relay thread writes them to the store
(throttled) and wakes the SSE streams on the loop. Cancel sets a shared flag the worker's
simulator polls; a job still waiting in the pool is simply withdrawn.
"""

from __future__ import annotations

import asyncio
import concurrent.futures as cf
import logging
import multiprocessing as mp
import threading
import time
from collections.abc import AsyncIterator, Callable
from dataclasses import dataclass, field
from typing import Any

from app import worker
from app.errors import describe
from app.store import Store
from weed_core.outcome import is_success, outcome_of

log = logging.getLogger("weed.jobs")

DEFAULT_TASK = "app.worker:simulate"
# Progress is written to SQLite at most this often per run (SSE watchers get every update).
DB_PROGRESS_INTERVAL_S = 0.5
INTERRUPTED_MESSAGE = "the service stopped before the run finished"


class QueueFullError(Exception):
    """The bounded queue has no room for another run."""


@dataclass
class RunState:
    """The live state of an active run, as SSE streams it."""

    status: str = "queued"
    progress: float = 0.0
    sim_time_s: float = 0.0
    slot: int = -1
    future: cf.Future[dict[str, Any]] | None = None
    changed: asyncio.Event = field(default_factory=asyncio.Event)
    last_db_write: float = 0.0

    def snapshot(self) -> dict[str, Any]:
        """What a progress event carries."""
        return {"status": self.status, "progress": self.progress, "sim_time_s": self.sim_time_s}


class JobRunner:
    """Run jobs in a process pool; at most ``queue_size`` queued or running at once."""

    def __init__(
        self,
        store: Store,
        *,
        workers: int,
        queue_size: int,
        task: str = DEFAULT_TASK,
        on_completed: Callable[[str], None] | None = None,
    ) -> None:
        self.store = store
        self.on_completed = on_completed
        self.workers = workers
        self.queue_size = queue_size
        self.task = task
        self._ctx = mp.get_context("spawn")
        self._queue: Any = self._ctx.Queue()
        self._flags: Any = self._ctx.Array("b", queue_size, lock=False)
        self._free_slots = list(range(queue_size))
        self._active: dict[str, RunState] = {}
        self._pool: cf.ProcessPoolExecutor | None = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._relay: threading.Thread | None = None
        self._closing = False

    # --- life cycle -------------------------------------------------------------------------

    async def start(self) -> None:
        """Create the pool and the relay thread; warm the workers up in the background."""
        self._loop = asyncio.get_running_loop()
        self._pool = self._new_pool()
        self._relay = threading.Thread(target=self._relay_loop, name="weed-progress", daemon=True)
        self._relay.start()
        for _ in range(self.workers):
            self._pool.submit(worker.warm_up)

    def _new_pool(self) -> cf.ProcessPoolExecutor:
        return cf.ProcessPoolExecutor(
            max_workers=self.workers,
            mp_context=self._ctx,
            initializer=worker.init_worker,
            initargs=(self._queue, self._flags),
        )

    async def stop(self) -> None:
        """Cancel every active run, mark it interrupted, and stop the workers."""
        self._closing = True
        for state in self._active.values():
            if state.slot >= 0:
                self._flags[state.slot] = 1
        pool = self._pool
        if pool is not None:
            processes = list(getattr(pool, "_processes", {}).values())
            pool.shutdown(wait=False, cancel_futures=True)
            deadline = time.monotonic() + 5.0
            for proc in processes:
                await asyncio.to_thread(proc.join, max(0.0, deadline - time.monotonic()))
                if proc.is_alive():
                    proc.terminate()
        for run_id in list(self._active):
            await asyncio.to_thread(
                self.store.finish_run_if_active,
                run_id,
                "interrupted",
                error=INTERRUPTED_MESSAGE,
            )
            self._set(run_id, status="interrupted")
        self._queue.put(("stop",))
        if self._relay is not None:
            await asyncio.to_thread(self._relay.join, 2.0)
        self._queue.close()
        self._queue.join_thread()

    # --- queries ----------------------------------------------------------------------------

    @property
    def running(self) -> int:
        """Runs a worker is simulating now."""
        return sum(1 for s in self._active.values() if s.status == "running")

    @property
    def queued(self) -> int:
        """Runs waiting for a worker."""
        return sum(1 for s in self._active.values() if s.status == "queued")

    def snapshot(self, run_id: str) -> dict[str, Any] | None:
        """The live state of an active run (None when it is not active)."""
        state = self._active.get(run_id)
        return None if state is None else state.snapshot()

    # --- submit and cancel ------------------------------------------------------------------

    def submit(self, run_id: str, spec: dict[str, Any]) -> None:
        """Queue a job; QueueFullError when the bounded queue is full."""
        if self._pool is None or self._closing:
            raise RuntimeError("the job runner is not running")
        if not self._free_slots:
            raise QueueFullError(f"{self.queue_size} runs are already queued or running")
        slot = self._free_slots.pop()
        self._flags[slot] = 0
        state = RunState(slot=slot)
        self._active[run_id] = state
        try:
            future = self._pool.submit(worker.execute, self.task, run_id, slot, spec)
        except cf.BrokenExecutor:
            self._pool = self._new_pool()
            future = self._pool.submit(worker.execute, self.task, run_id, slot, spec)
        state.future = future
        asyncio.get_running_loop().create_task(self._supervise(run_id, future))

    def cancel(self, run_id: str) -> bool:
        """Ask an active run to stop; False when it is not active."""
        state = self._active.get(run_id)
        if state is None:
            return False
        self._flags[state.slot] = 1
        if state.future is not None:
            state.future.cancel()  # only succeeds while it still waits for a worker
        return True

    async def _supervise(self, run_id: str, future: cf.Future[dict[str, Any]]) -> None:
        state = self._active[run_id]
        status = "completed"
        fields: dict[str, Any] = {}
        try:
            summary = await asyncio.wrap_future(future)
            if self._flags[state.slot]:
                status = "cancelled"
            # 100 % only when the mission was done: a robot disabled halfway got halfway.
            done = status == "completed" and is_success(outcome_of(status, summary))
            fields = {"summary": summary, "progress": 1.0 if done else None}
            if isinstance(summary, dict) and "sim_time_s" in summary:
                fields["sim_time_s"] = float(summary["sim_time_s"])
        except asyncio.CancelledError:
            status = "interrupted" if self._closing else "cancelled"
        except cf.CancelledError:
            status = "cancelled"
        except Exception as exc:  # the job failed: record why, keep the service up
            if self._flags[state.slot]:
                status = "cancelled"
            else:
                status = "failed"
                fields = {"error": f"the simulation failed: {describe(exc)}"}
                log.warning("run %s failed: %s", run_id, exc)
                if isinstance(exc, cf.BrokenExecutor) and not self._closing:
                    self._pool = self._new_pool()
        if self._closing and status != "completed":
            status = "interrupted"
            fields = {"error": INTERRUPTED_MESSAGE}
        fields = {k: v for k, v in fields.items() if v is not None}
        if status == "completed" and self.on_completed is not None:
            # In a thread, started before the run is recorded: e.g. parse the new log (complete
            # once the job has returned) while the store and the watchers hear of the end, so
            # the views the browser asks for next are ready sooner.
            threading.Thread(
                target=self._completed_hook, args=(run_id,), name="weed-completed", daemon=True
            ).start()
        await asyncio.to_thread(self.store.finish_run_if_active, run_id, status, **fields)
        self._set(
            run_id,
            status=status,
            progress=fields.get("progress", state.progress),
            sim_time_s=fields.get("sim_time_s", state.sim_time_s),
        )
        self._active.pop(run_id, None)
        self._free_slots.append(state.slot)

    def _completed_hook(self, run_id: str) -> None:
        assert self.on_completed is not None
        try:
            self.on_completed(run_id)
        except Exception:  # a hook is an optimisation; it must not break the runner
            log.exception("completion hook failed for run %s", run_id)

    # --- progress relay ---------------------------------------------------------------------

    def _relay_loop(self) -> None:
        """Thread: read worker messages, record them, wake the watchers on the loop."""
        while True:
            try:
                msg = self._queue.get()
            except (EOFError, OSError):
                return
            if msg[0] == "stop":
                return
            try:
                self._relay_one(msg)
            except Exception:  # a bad message must not stop the relay
                log.exception("progress relay failed on %r", msg)

    def _relay_one(self, msg: tuple[Any, ...]) -> None:
        kind, run_id = msg[0], msg[1]
        state = self._active.get(run_id)
        if state is None or self._loop is None:
            return
        if kind == "started":
            self.store.mark_started(run_id)
            self._loop.call_soon_threadsafe(self._set, run_id, "running")
        elif kind == "progress":
            fraction, sim_time_s = msg[2], msg[3]
            now = time.monotonic()
            if now - state.last_db_write >= DB_PROGRESS_INTERVAL_S:
                state.last_db_write = now
                self.store.set_progress(run_id, fraction, sim_time_s)
            self._loop.call_soon_threadsafe(self._set, run_id, None, fraction, sim_time_s)

    def _set(
        self,
        run_id: str,
        status: str | None = None,
        progress: float | None = None,
        sim_time_s: float | None = None,
    ) -> None:
        """On the loop: update the live state and wake whoever watches it."""
        state = self._active.get(run_id)
        if state is None:
            return
        if status is not None and state.status not in ("completed", "failed", "cancelled"):
            state.status = status
        if progress is not None:
            state.progress = progress
        if sim_time_s is not None:
            state.sim_time_s = sim_time_s
        state.changed.set()
        state.changed = asyncio.Event()

    async def watch(self, run_id: str, keepalive_s: float = 15.0) -> AsyncIterator[dict[str, Any]]:
        """Yield the run's state now and on every change until it ends; None means keep-alive."""
        state = self._active.get(run_id)
        if state is None:
            return
        while True:
            event = state.changed
            yield state.snapshot()
            if state.status not in ("queued", "running"):
                return
            try:
                await asyncio.wait_for(event.wait(), keepalive_s)
            except TimeoutError:
                yield {}
