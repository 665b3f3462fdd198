"""Planning jobs: each plan runs in a process of its own, followed by a thread of the server.

Planning is CPU-bound for seconds (the village: 2-3 s, with ``evaluate`` a campaign per
candidate), so it runs in a spawned process, niced like the simulation workers, and the event
loop never waits on it. A process per plan rather than a pool: the evaluation campaign starts
its own process pool inside the job, which a pool worker may not do, and a plan that ignores
its cancel flag can be terminated without breaking a pool for the others. At most
``settings.plans_at_once`` plans are queued or running; one more is refused (429).

The child puts ``("progress", fraction, message)``, then one of ``("result", payload)``,
``("refused", problem)`` (a :class:`~weed_core.planner.PlanError`: the input cannot be
planned), ``("cancelled",)`` or ``("failed", message)`` on its queue; the server's thread
writes them to the store.
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing as mp
import os
import queue
import threading
import time
from dataclasses import dataclass, field
from typing import Any

from app.settings import Settings
from app.store import Store
from app.store_plans import PLAN_INTERRUPTED_MESSAGE
from app.worker import WORKER_NICE

log = logging.getLogger("weed.plans")

PROGRESS_INTERVAL_S = 0.2  # the child reports at most this often (and every stage change)
DB_PROGRESS_INTERVAL_S = 0.5  # progress is written to SQLite at most this often
CANCEL_GRACE_S = 10.0  # a cancelled plan that has not stopped by then is terminated


class PlanLimitError(Exception):
    """Too many plans are queued or running already."""


@dataclass
class LivePlan:
    """What the server knows of a plan being made beyond its stored row."""

    mission_id: str
    process: Any
    cancel: Any  # a shared multiprocessing Value('b'): 1 asks the child to stop
    messages: Any
    progress: float = 0.0
    message: str = "starting"
    status: str = "queued"
    cancel_at: float | None = None
    thread: threading.Thread | None = None
    last_db_write: float = field(default=0.0)


class _Flag:
    """The child's view of the shared cancel value, as the planner polls it (``is_set``)."""

    def __init__(self, value: Any, parent: int) -> None:
        self.value, self.parent = value, parent

    def is_set(self) -> bool:
        # A server that died leaves nobody to read the plan: stop as if cancelled.
        return bool(self.value.value) or os.getppid() != self.parent


def plan_child(body: dict[str, Any], options: dict[str, Any], out: Any, cancel: Any) -> None:
    """The child process: plan the mission, put progress and the outcome on ``out``."""
    with contextlib.suppress(OSError, AttributeError):
        os.nice(WORKER_NICE)
    from app.orphans import exit_with_parent

    exit_with_parent()
    flag = _Flag(cancel, os.getppid())
    last_at, last_message = 0.0, ""

    def progress(fraction: float, message: str) -> None:
        nonlocal last_at, last_message
        now = time.monotonic()
        if now - last_at >= PROGRESS_INTERVAL_S or message != last_message or fraction >= 1.0:
            last_at, last_message = now, message
            out.put(("progress", float(fraction), str(message)))

    from weed_core.planner import PlanCancelled, PlanError

    try:
        out.put(("progress", 0.0, "starting"))
        payload = make_plan(body, options, progress, flag)
    except PlanCancelled:
        out.put(("cancelled",))
    except PlanError as exc:
        out.put(("refused", {"item": exc.item, "field": exc.field, "message": exc.message}))
    except Exception as exc:  # a bug or a resource limit: say so, the server stays up
        log.exception("plan failed")
        out.put(("failed", f"the planner failed: {exc}" if str(exc) else type(exc).__name__))
    else:
        out.put(("result", payload))


def make_plan(body: dict[str, Any], options: dict[str, Any], progress: Any, cancel: Any) -> Any:
    """Plan (and evaluate) the mission ``body``; return the plan's JSON (app.plan_payload)."""
    from app.plan_payload import plan_payload
    from weed_core.mission import Mission
    from weed_core.planner import PlanOptions, plan_mission

    mission = Mission.model_validate(body)
    opts = PlanOptions(
        target_class=options.get("target"),
        budget_s=options.get("budget"),
        reserve_fraction=options.get("reserve"),
        backups=int(options["backups"]),
        candidates=int(options["candidates"]),
        scan_points=int(options["scan_points"]),
        seed=int(options["seed"]),
    )
    evaluate = int(options.get("evaluate") or 0)

    def planning(fraction: float, message: str) -> None:
        # Planning is the first half when candidates are evaluated, the whole bar otherwise.
        progress(fraction * (0.4 if evaluate else 1.0), message)

    result = plan_mission(mission, opts, progress=planning, cancel=cancel)
    if evaluate:
        from weed_core.planner.evaluate import evaluate_candidates

        def evaluating(fraction: float, message: str) -> None:
            progress(0.4 + 0.6 * fraction, message)

        result = evaluate_candidates(
            result, evaluate, seed=opts.seed, workers=1, progress=evaluating, cancel=cancel
        )
    return plan_payload(result)


class PlanRunner:
    """Start, follow and cancel planning processes; at most ``plans_at_once`` at a time."""

    def __init__(self, store: Store, settings: Settings) -> None:
        self.store = store
        self.limit = settings.plans_at_once
        self._ctx = mp.get_context("spawn")
        self._active: dict[str, LivePlan] = {}
        self._lock = threading.Lock()
        self._closing = False

    def live(self, ident: str) -> LivePlan | None:
        """The live state of a plan being made here (None when it is not)."""
        return self._active.get(ident)

    @property
    def active(self) -> int:
        """Plans queued or running here."""
        return len(self._active)

    def start(
        self, ident: str, mission_id: str, body: dict[str, Any], options: dict[str, Any]
    ) -> None:
        """Start the stored, queued plan ``ident`` of a mission; PlanLimitError when full."""
        with self._lock:
            if self._closing:
                raise RuntimeError("the service is stopping")
            if len(self._active) >= self.limit:
                raise PlanLimitError(f"{len(self._active)} plans are already being made")
            messages = self._ctx.Queue()
            cancel = self._ctx.Value("b", 0, lock=False)
            process = self._ctx.Process(
                target=plan_child,
                args=(body, options, messages, cancel),
                name=f"weed-plan-{ident}",
                daemon=False,  # the evaluation starts a process pool of its own
            )
            live = LivePlan(mission_id, process=process, cancel=cancel, messages=messages)
            self._active[ident] = live
        try:
            process.start()
        except Exception:
            with self._lock:
                self._active.pop(ident, None)
            raise
        live.thread = threading.Thread(
            target=self._follow, args=(ident, live), name=f"weed-plan-{ident}", daemon=True
        )
        live.thread.start()

    def cancel(self, ident: str) -> bool:
        """Ask a plan being made to stop; False when it is not being made here."""
        live = self._active.get(ident)
        if live is None:
            return False
        live.cancel.value = 1
        live.cancel_at = live.cancel_at or time.monotonic()
        return True

    def cancel_mission(self, mission_id: str) -> int:
        """Stop every plan of a mission (it was deleted, plans and all); return how many."""
        idents = [i for i, live in list(self._active.items()) if live.mission_id == mission_id]
        return sum(self.cancel(i) for i in idents)

    def stop(self, timeout_s: float = 5.0) -> None:
        """Stop every plan (the service is going down); they end as interrupted."""
        with self._lock:
            self._closing = True
            active = list(self._active.items())
        for ident in (i for i, _ in active):
            self.cancel(ident)
        deadline = time.monotonic() + timeout_s
        for ident, live in active:
            if live.thread is not None:
                live.thread.join(max(0.0, deadline - time.monotonic()))
            if live.process.is_alive():
                live.process.terminate()
            self.store.finish_plan_if_active(ident, "interrupted", error=PLAN_INTERRUPTED_MESSAGE)

    # --- the following thread ---------------------------------------------------------------

    def _follow(self, ident: str, live: LivePlan) -> None:
        outcome: tuple[Any, ...] | None = None
        try:
            outcome = self._read(ident, live)
        except Exception:
            log.exception("plan %s: following it failed", ident)
        finally:
            self._finish(ident, live, outcome)

    def _read(self, ident: str, live: LivePlan) -> tuple[Any, ...] | None:
        """Relay the child's progress until its outcome arrives or it dies without one."""
        while True:
            try:
                msg = live.messages.get(timeout=0.25)
            except queue.Empty:
                if live.cancel_at and time.monotonic() - live.cancel_at > CANCEL_GRACE_S:
                    live.process.terminate()
                    return ("cancelled",)
                if not live.process.is_alive():
                    # Its last message may still be in the pipe: one more look, then give up.
                    try:
                        msg = live.messages.get(timeout=1.0)
                    except queue.Empty:
                        code = live.process.exitcode
                        return ("failed", f"the planning process ended (exit code {code})")
                else:
                    continue
            if msg[0] != "progress":
                return tuple(msg)
            if live.status == "queued":
                live.status = "running"
                self.store.update_plan(ident, status="running")
            live.progress, live.message = msg[1], msg[2]
            now = time.monotonic()
            if now - live.last_db_write >= DB_PROGRESS_INTERVAL_S:
                live.last_db_write = now
                self.store.update_plan(ident, progress=msg[1], message=msg[2])

    def _finish(self, ident: str, live: LivePlan, outcome: tuple[Any, ...] | None) -> None:
        kind = outcome[0] if outcome else "failed"
        fields: dict[str, Any] = {}
        if kind == "result":
            status = "completed"
            fields = {"result": outcome[1], "progress": 1.0, "message": "done"}  # type: ignore[index]
        elif kind == "refused":
            status = "failed"
            problem = outcome[1]  # type: ignore[index]
            fields = {"error": _problem_text(problem), "problems": [problem]}
        elif kind == "cancelled":
            status = "cancelled"
        else:
            status = "failed"
            fields = {"error": outcome[1] if outcome else "the planner stopped unexpectedly"}
        if self._closing and status != "completed":
            status, fields = "interrupted", {"error": PLAN_INTERRUPTED_MESSAGE}
        try:
            self.store.finish_plan_if_active(ident, status, **fields)
        finally:
            # The slot is free once the end is stored: a client that saw it may start the next.
            with self._lock:
                self._active.pop(ident, None)
            live.process.join(2.0)
            if live.process.is_alive():
                live.process.terminate()


def _problem_text(problem: dict[str, Any]) -> str:
    """One line naming the item and field of a refused plan."""
    where = problem["item"] + (f" {problem['field']}" if problem["field"] else "")
    return f"{where}: {problem['message']}"
