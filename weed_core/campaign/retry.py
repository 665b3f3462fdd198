"""The retry bookkeeping both engines share: a run lost with its worker is tried once more.

The contract is "a run that kills its worker is tried once more, then reported as an ``error``
row; a run that merely died with it spends nothing" (:meth:`Attempts.lost` against
:meth:`Attempts.again`; who is which: :mod:`weed_core.campaign.placement`). Keeping the count in
one place is what makes the local pool and a Dask cluster agree on what "once" means.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Container, Iterable

MAX_ATTEMPTS = 2  # the first try and one retry
# Resubmissions of a run that did not fail itself (its input or its stored result went with a
# worker another run killed): free, but bounded, so a cluster that keeps losing workers ends.
MAX_FREE_RESUBMITS = 8


class Attempts:
    """The runs still to simulate, in order, and how many times each has been started.

    >>> a = Attempts([4, 5])
    >>> a.take(), a.lost(4), a.take(), a.lost(4), a.take()
    (4, True, 4, False, 5)
    """

    def __init__(
        self,
        indices: Iterable[int],
        max_attempts: int = MAX_ATTEMPTS,
        max_free: int = MAX_FREE_RESUBMITS,
    ) -> None:
        self.todo: deque[int] = deque(indices)
        self.max_attempts = max_attempts
        self.max_free = max_free
        self._tries: dict[int, int] = {}
        self._free: dict[int, int] = {}

    def __bool__(self) -> bool:
        """True while some run is waiting to be started."""
        return bool(self.todo)

    def __len__(self) -> int:
        """How many runs are waiting to be started."""
        return len(self.todo)

    def take(self, skip: Container[int] = ()) -> int:
        """Return the next run to start and count the attempt (IndexError when none waits).

        Runs in ``skip`` stay queued (the Dask engine keeps runs that must run alone for an idle
        worker); they are few and at the front, so looking past them is cheap.
        """
        for k, index in enumerate(self.todo):
            if index not in skip:
                del self.todo[k]
                return self._start(index)
        raise IndexError("no run waits to be started")

    def take_run(self, index: int) -> int:
        """Take run ``index`` out of the queue and count the attempt (ValueError if not queued)."""
        self.todo.remove(index)
        return self._start(index)

    def _start(self, index: int) -> int:
        self._tries[index] = self._tries.get(index, 0) + 1
        return index

    def tries(self, index: int) -> int:
        """How many times run ``index`` has been started."""
        return self._tries.get(index, 0)

    def lost(self, index: int) -> bool:
        """Record that run ``index`` was lost: True if it is queued again (first), False if spent.

        A retried run goes to the front of the queue, so a campaign's last runs are not held up
        behind it and its row arrives about when it would have.
        """
        if self.tries(index) < self.max_attempts:
            self.todo.appendleft(index)
            return True
        return False

    def again(self, index: int) -> bool:
        """Queue run ``index`` again without counting the attempt (not its fault).

        For a run that lost its input, or its finished result, with a worker that another run
        killed. True if queued; False once it has been resubmitted ``max_free`` times.
        """
        free = self._free.get(index, 0)
        if free >= self.max_free:
            return False
        self._free[index] = free + 1
        self._tries[index] = max(0, self.tries(index) - 1)
        self.todo.appendleft(index)
        return True

    def done(self, index: int) -> None:
        """Forget run ``index`` (it has its row): memory stays flat over a long campaign."""
        self._tries.pop(index, None)
        self._free.pop(index, None)
