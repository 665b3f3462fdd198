"""One campaign's runs on a Dask cluster: placement, the wait for rows and the retry rule.

The engine places each run on a named worker itself (:mod:`weed_core.campaign.placement`):
one run per free worker thread, counting other clients' tasks, never more, so every thread of
the cluster has a run and no run waits on a worker behind another. The rest wait in our own
queue, so the scheduler's and our memory stay bounded for any campaign size. The live workers
and their thread counts are read again every ``REFRESH_S`` and after a worker's death: a worker
that joins gets runs at once, and a run bound to a worker that has left is noticed even when
Dask reports nothing for it (it would wait for that worker for ever). Campaigns on one
scheduler share its threads, each at most its equal part (rounded down, at least one).

A finishing future wakes the loop (a done callback), so the next run is submitted as soon as a
thread is free, not at the next poll: with runs of 0.15 s, a 50 ms poll left each thread idle
for up to a third of a run (2 workers x 1 thread, 40 runs of ``mod-qe1-road``: 18-19 runs/s polled,
27-28 woken; ``bench/bench_campaign_dask.py``).
"""

from __future__ import annotations

import itertools
import logging
import sys
import threading
import time
import uuid
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

from weed_core.campaign.placement import OTHERS, Death, Slots, Verdict, last_death, verdict
from weed_core.campaign.retry import Attempts
from weed_core.campaign.run import RunRow, error_row
from weed_core.campaign.spec import CampaignSpec

Task = Callable[[str, CampaignSpec, int], RunRow]

log = logging.getLogger("weed.campaign.dask")

POLL_S = 0.05  # how often cancel is looked at while no run finishes, s
REFRESH_S = 0.5  # how often the live workers and their tasks are read again, s
# How long the campaign waits for a worker when every worker has died (nannies restart them in
# seconds, a minute on a machine under heavy load; a cluster with none for this long has gone), s.
REJOIN_TIMEOUT_S = 120.0


@dataclass(frozen=True)
class _Placed:
    index: int
    worker: str
    key: str


class CampaignRuns:
    """The runs of one campaign on the cluster, from the first submission to the last row."""

    def __init__(
        self,
        client: Any,
        task: Task,
        mission_json: str,
        spec: CampaignSpec,
        todo: Attempts,
        cancel: threading.Event | None = None,
        window: int | None = None,
    ) -> None:
        from distributed import KilledWorker

        self.killed_worker: type[BaseException] = KilledWorker
        self.client, self.task, self.spec, self.todo = client, task, spec, todo
        self.mission_json, self.cancel, self.window = mission_json, cancel, window
        self.mission = client.scatter(mission_json, broadcast=True, hash=False)
        self.tag = uuid.uuid4().hex[:12]
        self.submissions = itertools.count()
        self.live: dict[Any, _Placed] = {}
        self.slots = Slots()
        self.alone: set[int] = set()  # runs that died with a worker: each runs alone from then on
        self.waiting_alone: list[int] = []  # those of them queued, in order
        self.recorded: dict[str, Death] = {}  # deaths the scheduler's log could not tell
        self.wake = threading.Event()  # set by every future as it finishes
        self.next_refresh = 0.0
        self.no_worker_since: float | None = None
        self.campaigns = 1  # campaigns of this project on the scheduler, this one included

    def rows(self) -> Iterator[RunRow]:
        """Place runs and yield their rows until every run has one (or cancel is set)."""
        while self.live or self.todo:
            if self.cancel is not None and self.cancel.is_set():
                return
            self.wake.clear()  # before looking: a run finishing after the look wakes the wait
            fresh = time.monotonic() >= self.next_refresh
            if fresh:
                yield from self._refresh()
            done = [f for f in self.live if f.done()]
            for fut in done:
                row = self._finished(fut)
                if row is not None:
                    yield row
            if done or fresh:
                self._fill()
            if not done:
                self.wake.wait(POLL_S)

    def cancel_live(self) -> None:
        """Cancel the runs still in flight (a cancel, an error, or a consumer that stopped)."""
        if self.live:
            self.client.cancel(list(self.live))

    def _refresh(self) -> Iterator[RunRow]:
        """Read the live workers again; runs placed on a worker that has left are lost with it."""
        self.next_refresh = time.monotonic() + REFRESH_S
        self.slots.refresh(self.client.nthreads(), self.client.processing())
        self.campaigns = _campaigns_on(self.client)
        gone = self.slots.gone()
        for fut, p in list(self.live.items()):
            if p.worker in gone and not fut.done():
                # Bound to a worker that is no more: it would wait for it for ever.
                del self.live[fut]
                self.client.cancel([fut])
                row = self._lost(p, "its worker left the cluster", left=True)
                if row is not None:
                    yield row
        if self.slots.threads:
            self.no_worker_since = None
        elif self.no_worker_since is None:
            self.no_worker_since = time.monotonic()
        elif time.monotonic() - self.no_worker_since > REJOIN_TIMEOUT_S:
            raise RuntimeError(f"the Dask cluster has had no worker for {REJOIN_TIMEOUT_S:.0f} s")

    def _fill(self) -> None:
        """Submit runs to free worker threads: lone runs to idle workers first, then the rest."""
        if not self.todo or not self.slots.threads:
            return
        if self.mission.status != "finished":
            # Every worker that held the mission has died (a run that kills workers does
            # that): hand it out again, or every later run would be cancelled.
            self.mission = _scatter_again(self.client, self.mission_json, self.cancel, self.mission)
            self.next_refresh = 0.0  # workers have come and gone meanwhile
        # Campaigns on one cluster share its threads: each refills a thread the moment its run
        # ends, so without a share the first to start would hold them all until its last run.
        share = max(1, sum(self.slots.threads.values()) // self.campaigns)
        budget = min(self.window or sys.maxsize, share) - len(self.live)
        while self.waiting_alone and budget > 0:
            worker = self.slots.idle()
            if worker is None:
                break
            self._submit(self.todo.take_run(self.waiting_alone.pop(0)), worker, alone=True)
            budget -= 1
        # A worker of several threads, refilled as each run ends, would never be idle.
        self.slots.drain(len(self.waiting_alone))
        skip = set(self.waiting_alone)
        while budget > 0 and len(self.todo) > len(skip):
            worker = self.slots.for_next()
            if worker is None:
                break
            self._submit(self.todo.take(skip), worker)
            budget -= 1

    def _submit(self, index: int, worker: str, alone: bool = False) -> None:
        # A key of its own per submission: a resubmission under the key of the cancelled one
        # could be handed that one's state straight back.
        key = f"weed-run-{self.tag}-{index}-{next(self.submissions)}"
        fut = self.client.submit(
            self.task,
            self.mission,
            self.spec,
            index,
            key=key,
            pure=False,
            workers=[worker],
            # Never moved by Dask: to a worker that has other runs, it would wait behind them.
            allow_other_workers=False,
        )
        self.live[fut] = _Placed(index, worker, key)
        self.slots.place(worker, key, alone=alone)
        fut.add_done_callback(lambda _: self.wake.set())

    def _finished(self, fut: Any) -> RunRow | None:
        """Book a finished future: its row, a retry, or an error row when it is spent."""
        p = self.live.pop(fut)
        status = fut.status  # read once: the client's thread may change it meanwhile
        try:
            if status == "finished":
                row = _result(fut)
                if row is not None:
                    self.slots.remove(p.worker, p.key)
                    self._forget(p.index)
                    return row
                return self._lost(p, "its result was lost before it was gathered")
            if status != "error":
                # Cancelled or lost: its input or its stored result went with a worker.
                return self._lost(p, f"its result was {status} with its worker")
            exc = _exception(fut)
            if isinstance(exc, self.killed_worker):
                return self._lost(p, _why(exc), left=True)
            if fut.status != "error":  # cancelled meanwhile: not the task's own error
                return self._lost(p, f"its result was {fut.status} with its worker")
            # The task itself raised: that is an attempt of its own.
            self.slots.remove(p.worker, p.key)
            if self.todo.lost(p.index):
                return None
            self._forget(p.index)
            return error_row(self.spec, p.index, f"lost on the cluster: {_why(exc)}"[:500])
        finally:
            fut.release()

    def _lost(self, p: _Placed, why: str, left: bool = False) -> RunRow | None:
        """Book a run lost on the cluster: it spends its try only if it killed its worker alone.

        ``left``: Dask says its worker died (``KilledWorker``), or the worker left the cluster.
        Otherwise it may still have: the scheduler's log of the worker says.
        """
        death = self._death(p.worker, left)
        said = Verdict.ABSENT if death is None else verdict(p.key, death)
        self.slots.remove(p.worker, p.key)
        if death is not None:
            self.slots.left(p.worker)  # no more runs for it, before the workers are read again
            self.next_refresh = 0.0
        if said is Verdict.GUILTY:
            self.alone.add(p.index)
            if self.todo.lost(p.index):
                self.waiting_alone.append(p.index)
                return None
            self._forget(p.index)
            msg = f"lost on the cluster: its worker died running it alone, twice ({why})"
            return error_row(self.spec, p.index, msg[:500])
        if said is Verdict.SHARED:
            self.alone.add(p.index)
        if self.todo.again(p.index):
            if p.index in self.alone:
                self.waiting_alone.append(p.index)
            return None
        self._forget(p.index)
        msg = f"lost on the cluster {self.todo.max_free} times: {why}"
        return error_row(self.spec, p.index, msg[:500])

    def _death(self, worker: str, left: bool) -> Death | None:
        """What ``worker`` was processing when it left (None if it has not left).

        From the scheduler's log of the worker's events. Without the log (an error asking for
        it) and ``left``, our own record stands in, taken at the first of its runs we book, so
        the runs booked after it see the same company.
        """
        try:
            death = last_death(self.client.get_events(worker))
        except Exception as exc:
            log.warning("no event log of worker %s (%s): using our own record", worker, exc)
            death = None
        if death is not None or not left:
            return death
        if worker not in self.recorded:
            keys = set(self.slots.ours.get(worker, ()))
            if self.slots.others.get(worker):
                keys.add(OTHERS)
            self.recorded[worker] = Death(frozenset(keys))
        return self.recorded[worker]

    def _forget(self, index: int) -> None:
        self.todo.done(index)
        self.alone.discard(index)


def _campaigns_on(client: Any) -> int:
    """How many campaigns of this project run on the client's scheduler (1 if it will not say).

    The count is the one the engine keeps there while it holds the allowed failures at 0. The
    function is a lambda, so cloudpickle sends its code: the scheduler needs no copy of us.
    """
    try:
        count = client.run_on_scheduler(lambda dask_scheduler: dask_scheduler._weed_campaigns)
    except Exception:
        return 1
    return max(1, int(count))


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
    """Return a finished future's row, or None when its result was lost before we gathered it.

    A result lives in the memory of the worker that computed it until it is gathered, so a
    worker that another run kills just after this one finished loses this row too: it is
    submitted again without spending an attempt (the run did not fail).
    """
    try:
        row: RunRow = fut.result()
    except Exception:
        return None
    return row


def _exception(fut: Any) -> BaseException:
    """Return an erred future's exception (or the error fetching it: it went with its worker)."""
    try:
        exc: BaseException = fut.exception()
    except Exception as lost:
        return lost
    return exc


def _why(exc: BaseException) -> str:
    """Say why an erred future holds no row."""
    return f"{type(exc).__name__}: {exc}"
