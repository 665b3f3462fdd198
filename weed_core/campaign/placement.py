"""Where the Dask engine puts each run, and whose fault a worker's death is.

Dask places tasks itself, and while one worker restarts it queues two runs on the other, even a
one-thread worker: a run queued behind one that kills its worker dies with it (Dask marks both
``KilledWorker``) although it never started. So the engine places every run itself, on a named
worker (a strict restriction: Dask never moves it), never more runs on a worker than its
threads have room for, counting the tasks other clients have there (:class:`Slots`).

Whose fault a death is (:func:`verdict`), from the scheduler's own record of what was
*processing* on the worker when it left (its ``remove-worker`` event: the tasks assigned to
it, running or waiting for a thread there):

- the run was the only task there: it killed its worker (**guilty**), and spends a try;
- it shared the worker with other tasks (a worker of several threads): nobody can be told
  apart, so every run there is submitted again without spending a try (**shared**), each to
  run *alone* on a worker from then on, where its next death does tell;
- it was not processing there (submitted just after the worker left, its finished result
  went with the worker, or the worker was retired on purpose): it is submitted again without
  spending a try and without any other consequence (**absent**).

On one-thread workers every run is alone, so the run that kills its worker is tried exactly
twice, as on the local engine (one run per worker process), and no other run spends anything.
On workers of T threads it can be tried three times: once in company (free), then twice alone.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from enum import Enum
from typing import Any

OTHERS = "<tasks of other clients>"  # stands for them in a death recorded without the log


class Verdict(Enum):
    """What a worker's death means for one run that was placed on it."""

    GUILTY = "guilty"  # the only task on the worker that died: it spends a try
    SHARED = "shared"  # died in company: free, then runs alone
    ABSENT = "absent"  # not processing there when it left: free


@dataclass(frozen=True)
class Death:
    """What a worker held when it left: the keys processing on it, and whether it was retired."""

    processing: frozenset[str]
    expected: bool = False  # retired or closed on purpose: nobody killed it


def verdict(key: str, death: Death) -> Verdict:
    """Say whether the run of ``key`` killed the worker that left as ``death`` says."""
    if death.expected or key not in death.processing:
        return Verdict.ABSENT
    if death.processing == {key}:
        return Verdict.GUILTY
    return Verdict.SHARED


def last_death(events: Iterable[tuple[float, Any]]) -> Death | None:
    """Return the last ``remove-worker`` event of a worker's scheduler log as a Death."""
    found = None
    for _, msg in events:
        if isinstance(msg, dict) and msg.get("action") == "remove-worker":
            keys = frozenset(str(k) for k in msg.get("processing-tasks", ()))
            found = Death(keys, bool(msg.get("expected", False)))
    return found


@dataclass
class Slots:
    """The live workers' thread slots: which of our runs holds which, and where the next goes.

    >>> s = Slots()
    >>> s.refresh({"a": 1, "b": 2}, {"a": ["x"], "b": []})  # "x": another client's task
    >>> s.for_next(), s.free("a")
    ('b', 0)
    >>> s.place("b", "k1"); s.place("b", "k2"); s.for_next() is None
    True
    """

    threads: dict[str, int] = field(default_factory=dict)  # live workers and their threads
    others: dict[str, int] = field(default_factory=dict)  # other clients' tasks on each
    ours: dict[str, set[str]] = field(default_factory=dict)  # our keys on each worker
    alone: dict[str, str] = field(default_factory=dict)  # worker -> the key running alone there
    reserved: set[str] = field(default_factory=set)  # drained for runs that must run alone

    def refresh(self, threads: Mapping[str, int], processing: Mapping[str, Iterable[str]]) -> None:
        """Take the scheduler's current workers, thread counts and tasks processing on each."""
        self.threads = {w: n for w, n in threads.items() if n > 0}
        mine = set().union(*self.ours.values())
        self.others = {
            w: sum(1 for k in keys if k not in mine)
            for w, keys in processing.items()
            if w in self.threads
        }
        self.reserved &= self.threads.keys()

    def load(self, worker: str) -> int:
        """Tasks on ``worker``: ours and other clients'."""
        return len(self.ours.get(worker, ())) + self.others.get(worker, 0)

    def free(self, worker: str) -> int:
        """Room for another run on ``worker`` (none while it is drained or holds a lone run)."""
        if worker in self.alone or worker in self.reserved:
            return 0
        return max(0, self.threads.get(worker, 0) - self.load(worker))

    def for_next(self) -> str | None:
        """Return the live worker with the most room (None when every slot is taken)."""
        best = max(sorted(self.threads), key=self.free, default=None)
        return best if best is not None and self.free(best) > 0 else None

    def idle(self) -> str | None:
        """Return a live worker with no task on it at all (a drained one first), or None."""
        idle = [w for w in sorted(self.threads) if w not in self.alone and self.load(w) == 0]
        idle.sort(key=lambda w: w not in self.reserved)
        return idle[0] if idle else None

    def drain(self, wanted: int) -> None:
        """Keep ``wanted`` workers free of new runs until they are idle, for lone runs.

        Without it a worker of several threads, refilled as each run ends, never goes idle.
        The least loaded are drained: they are idle soonest.
        """
        while len(self.reserved) > wanted:
            self.reserved.remove(max(sorted(self.reserved), key=self.load))
        while len(self.reserved) < wanted:
            left = [w for w in sorted(self.threads) if w not in self.alone]
            left = [w for w in left if w not in self.reserved]
            if not left:
                return
            self.reserved.add(min(left, key=self.load))

    def place(self, worker: str, key: str, alone: bool = False) -> None:
        """Record that our run ``key`` went to ``worker`` (``alone``: nothing else goes there)."""
        self.ours.setdefault(worker, set()).add(key)
        if alone:
            self.alone[worker] = key
            self.reserved.discard(worker)

    def remove(self, worker: str, key: str) -> None:
        """Record that our run ``key`` left ``worker`` (finished, failed or cancelled)."""
        keys = self.ours.get(worker)
        if keys is not None:
            keys.discard(key)
            if not keys:
                del self.ours[worker]
        if self.alone.get(worker) == key:
            del self.alone[worker]

    def left(self, worker: str) -> None:
        """Record that ``worker`` has left the cluster (until the workers are read again)."""
        self.threads.pop(worker, None)
        self.reserved.discard(worker)

    def gone(self) -> set[str]:
        """Workers that hold runs of ours but are no longer live (they left the cluster)."""
        return {w for w in self.ours if w not in self.threads}
