"""The Dask engine: runs spread over a ``distributed`` cluster (``dask worker`` processes).

The mission is scattered to every worker once (broadcast) and each task carries only the spec
and its run index. The engine places each run on a free worker thread itself, never more runs
on a worker than it has threads (:mod:`weed_core.campaign.dask_runs`): every thread has a run,
no run waits on a worker behind another, and the rest wait in our own queue.

A run lost with its worker is retried exactly once, as on the local engine (the shared
:class:`~weed_core.campaign.retry.Attempts`), and only a run that was alone on the worker that
died spends that try. One that died in company (a worker of several threads) is submitted again
for free and from then on runs alone; one that was not running there (its finished result or
its input went with the worker) is submitted again for free; the full rule is in
:mod:`weed_core.campaign.placement`. Free resubmissions are bounded (``MAX_FREE_RESUBMITS``).
A task that raises spends its try as well.

Dask would retry a lost run on its own first (``distributed.scheduler.allowed-failures``, 3
by default), so while a campaign runs the engine sets the scheduler's allowed failures to 0 and
puts the old value back when the last campaign on that scheduler ends: a run that was processing
on the worker that died is then reported at once (``KilledWorker``). Without that setting the
run, bound to its dead worker, would wait for it; the engine's next look at the workers finds it.
"""

from __future__ import annotations

import contextlib
import logging
import threading
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

from weed_core.campaign.dask_runs import CampaignRuns
from weed_core.campaign.retry import Attempts
from weed_core.campaign.run import RunRow, simulate_run
from weed_core.campaign.spec import CampaignSpec

Task = Callable[[str, CampaignSpec, int], RunRow]

log = logging.getLogger("weed.campaign.dask")

CONNECT_TIMEOUT_S = 10.0


@dataclass
class DaskEngine:
    """Runs a campaign on the Dask cluster whose scheduler listens at ``address``."""

    address: str
    task: Task = simulate_run
    window: int | None = None  # most runs in flight; default: every free thread of the cluster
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
        with contextlib.ExitStack() as stack:
            stack.callback(client.close)
            run = CampaignRuns(client, self.task, mission_json, spec, todo, cancel, self.window)
            stack.enter_context(_no_scheduler_retries(client))
            stack.callback(run.cancel_live)  # first on the way out
            yield from run.rows()


@contextlib.contextmanager
def _no_scheduler_retries(client: Any) -> Iterator[None]:
    """Hold the scheduler's allowed failures at 0 while this campaign runs (reference counted).

    The functions run on the scheduler are closures, so cloudpickle sends their code: the
    scheduler needs no copy of this project. A scheduler that refuses (pickling disabled) keeps
    its own retries, which the log says: a run bound to a worker that died then waits for it,
    until the engine's next look at the workers.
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
            "could not set the scheduler's allowed failures to 0 (%s): a run lost with "
            "its worker is noticed only at the next look at the workers",
            exc,
        )
        yield
        return
    try:
        yield
    finally:
        with contextlib.suppress(Exception):
            client.run_on_scheduler(release)


def dask_engine(address: str, *, task: Task = simulate_run) -> DaskEngine:
    """Return the engine that runs a campaign on the Dask scheduler at ``address``."""
    return DaskEngine(address, task=task)
