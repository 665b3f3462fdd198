"""The Dask engine: runs spread over a ``distributed`` cluster (``dask worker`` processes).

The mission is scattered to every worker once (broadcast) and each task carries only the spec
and its run index. At most ``window`` runs (one per worker thread) are submitted at a time, so
the scheduler's and our memory stay bounded for any campaign size.

A run lost with its worker is retried exactly once, as on the local engine (the shared
:class:`~weed_core.campaign.retry.Attempts`). Only a run that was *running* when its worker
died (Dask marks it erred, ``KilledWorker``) or that raised spends that retry: with one run
per worker thread it is the one that killed the worker. A run that merely lost its input or
its finished, not yet gathered result with that worker (Dask reports it cancelled or lost)
did nothing wrong and is submitted again for free (bounded by ``MAX_FREE_RESUBMITS``).

Dask would retry a lost run on its own first (``distributed.scheduler.allowed-failures``, 3
by default) before raising ``KilledWorker``, so while a campaign runs the engine sets the
scheduler's allowed failures to 0 and puts the old value back when the last campaign on that
scheduler ends: a crashing run then costs two workers, not eight.
"""

from __future__ import annotations

import contextlib
import itertools
import logging
import threading
import time
import uuid
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

from weed_core.campaign.retry import Attempts
from weed_core.campaign.run import RunRow, error_row, simulate_run
from weed_core.campaign.spec import CampaignSpec

Task = Callable[[str, CampaignSpec, int], RunRow]

log = logging.getLogger("weed.campaign.dask")

POLL_S = 0.05  # how often finished runs and cancel are looked at, s
CONNECT_TIMEOUT_S = 10.0
# How long the mission waits for a worker to hand it to when every worker has died (nannies
# restart them in seconds, a minute on a machine under heavy load; a cluster with none for
# this long has gone), s.
REJOIN_TIMEOUT_S = 120.0


@dataclass
class DaskEngine:
    """Runs a campaign on the Dask cluster whose scheduler listens at ``address``."""

    address: str
    task: Task = simulate_run
    window: int | None = None  # runs in flight; default one per thread of the cluster
    connect_timeout_s: float = CONNECT_TIMEOUT_S
    name: str = field(default="dask", init=False)

    def _client(self) -> Any:
        try:
            from distributed import Client
        except ImportError as exc:  # pragma: no cover - a dependency of the project
            raise RuntimeError("the Dask engine needs dask[distributed] installed") from exc
        try:
            return Client(  # type: ignore[no-untyped-call]
                self.address, timeout=self.connect_timeout_s, set_as_default=False
            )
        except (OSError, TimeoutError) as exc:
            raise RuntimeError(
                f"cannot reach the Dask scheduler at {self.address}: {exc}"
            ) from None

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
        client = self._client()
        stack = contextlib.ExitStack()
        tag = uuid.uuid4().hex[:12]
        live: dict[Any, int] = {}
        submissions = itertools.count()
        try:
            threads = sum(client.nthreads().values()) or 1
            # One run per thread: a task queued behind another on a worker that dies is
            # counted by Dask as lost with it, so more in flight would fail innocent runs. The
            # idle gap this leaves is one scheduler round trip per run, against runs of seconds.
            window = self.window or threads
            mission = client.scatter(mission_json, broadcast=True, hash=False)
            stack.enter_context(_no_scheduler_retries(client))

            def submit() -> None:
                nonlocal mission
                if todo and mission.status != "finished":
                    # Every worker that held the mission has died (a run that kills workers
                    # does that): hand it out again, or every later run would be cancelled.
                    mission = _scatter_again(client, mission_json, cancel, mission)
                while todo and len(live) < window:
                    i = todo.take()
                    # A key of its own per submission: a resubmission under the key of the
                    # cancelled one could be handed that one's state straight back.
                    key = f"weed-run-{tag}-{i}-{next(submissions)}"
                    live[client.submit(self.task, mission, spec, i, key=key, pure=False)] = i

            submit()
            while live:
                if cancel is not None and cancel.is_set():
                    return
                # Polling the window's futures (at most a few dozen) keeps cancel within a
                # poll and needs no default client, which a web app must not install.
                done = [f for f in live if f.done()]
                if not done:
                    time.sleep(POLL_S)
                    continue
                for fut in done:
                    i = live.pop(fut)
                    row = _result(fut)
                    if row is not None:
                        todo.done(i)
                        yield row
                    elif fut.status != "error":
                        # Cancelled or lost, not erred: its input or its stored result went
                        # with a worker another run killed. Not an attempt of its own.
                        if not todo.again(i):
                            todo.done(i)
                            why = f"lost on the cluster {todo.max_free} times: {_why(fut)}"
                            yield error_row(spec, i, why[:500])
                    elif not todo.lost(i):
                        todo.done(i)
                        yield error_row(spec, i, f"lost on the cluster: {_why(fut)}"[:500])
                    fut.release()
                submit()
        finally:
            if live:
                client.cancel(list(live))
            stack.close()
            client.close()


@contextlib.contextmanager
def _no_scheduler_retries(client: Any) -> Iterator[None]:
    """Hold the scheduler's allowed failures at 0 while this campaign runs (reference counted).

    The functions run on the scheduler are closures, so cloudpickle sends their code: the
    scheduler needs no copy of this project. A scheduler that refuses (pickling disabled) keeps
    its own retries on top of ours, which the log says.
    """

    def hold(dask_scheduler: Any) -> int:
        s = dask_scheduler
        count = getattr(s, "_weed_campaigns", 0)
        if count == 0:
            s._weed_saved_allowed_failures = s.allowed_failures
        s._weed_campaigns = count + 1
        s.allowed_failures = 0
        return int(s.allowed_failures)

    def release(dask_scheduler: Any) -> int:
        s = dask_scheduler
        s._weed_campaigns = max(0, getattr(s, "_weed_campaigns", 1) - 1)
        if s._weed_campaigns == 0:
            s.allowed_failures = getattr(s, "_weed_saved_allowed_failures", s.allowed_failures)
        return int(s.allowed_failures)

    try:
        client.run_on_scheduler(hold)
    except Exception as exc:
        log.warning(
            "could not set the scheduler's allowed failures to 0 (%s): a lost run "
            "may be retried by Dask as well",
            exc,
        )
        yield
        return
    try:
        yield
    finally:
        with contextlib.suppress(Exception):
            client.run_on_scheduler(release)


def _scatter_again(
    client: Any, mission_json: str, cancel: threading.Event | None, lost: Any
) -> Any:
    """Hand the mission out again once a worker is back (every worker that held it died).

    Right after the last worker dies there is none to scatter to ("No valid workers found"):
    wait for one (a nanny restarts it) instead of failing the campaign. A cancel while waiting
    returns the ``lost`` future: the caller's loop sees the cancel next and stops.
    """
    deadline = time.monotonic() + REJOIN_TIMEOUT_S
    while True:
        try:
            client.wait_for_workers(1, timeout=2.0)
            return client.scatter(mission_json, broadcast=True, hash=False, timeout=10.0)
        except (TimeoutError, OSError) as exc:
            if time.monotonic() > deadline:
                raise RuntimeError(
                    f"the Dask cluster has had no worker for {REJOIN_TIMEOUT_S:.0f} s: {exc}"
                ) from None
            if cancel is not None and cancel.is_set():
                return lost


def _result(fut: Any) -> RunRow | None:
    """Return a finished future's row, or None when it failed or its result was lost.

    A result lives in the memory of the worker that computed it until it is gathered, so a
    worker that another run kills just after this one finished loses this row too: it is
    submitted again without spending an attempt (the run did not fail).
    """
    if fut.status != "finished":
        return None
    try:
        row: RunRow = fut.result()
    except Exception:
        return None
    return row


def _why(fut: Any) -> str:
    """Say why a finished future holds no row (an error, or cancelled by the cluster)."""
    if fut.status == "error":
        try:
            exc = fut.exception()
        except Exception as lost:  # the error itself went with its worker
            exc = lost
        return f"{type(exc).__name__}: {exc}"
    return f"its result was {fut.status} with its worker"


def dask_engine(address: str, *, task: Task = simulate_run) -> DaskEngine:
    """Return the engine that runs a campaign on the Dask scheduler at ``address``."""
    return DaskEngine(address, task=task)
