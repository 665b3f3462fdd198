"""A small LRU cache whose values are made once per key, however many threads ask at once.

The run views are asked for together: when a run ends the service parses its log in the
background (``app.main``'s completion hook) while the browser already asks for the map, the
plots and the slider. A plain cache let the hook and the first request parse the same 5 MB log
at the same time, each slowed by the other under the GIL: a finale's trajectory came 1.2-1.5 s
after its summary at a load average of 14-16, both parses ending together (bench/
bench_run_wait.py; 0.5-0.6 s before -> 0.12-0.26 s after at load 9-17). Here the later callers
wait for the first one's result instead.
"""

from __future__ import annotations

import concurrent.futures as cf
import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import Generic, TypeVar

K = TypeVar("K", bound=Hashable)
V = TypeVar("V")


class OnceCache(Generic[K, V]):
    """Keep the ``size`` most recently used values; make each missing one once.

    A value being made is shared: callers that ask for its key meanwhile wait for it. When
    making it raises, every waiter gets that exception and nothing is kept, so the next call
    tries again.
    """

    def __init__(self, size: int) -> None:
        self.size = size
        self._lock = threading.Lock()
        self._done: OrderedDict[K, V] = OrderedDict()
        self._making: dict[K, cf.Future[V]] = {}

    def get(self, key: K, make: Callable[[], V]) -> V:
        """The value of ``key``, made by ``make()`` unless kept or being made by another call."""
        with self._lock:
            if key in self._done:
                self._done.move_to_end(key)
                return self._done[key]
            pending = self._making.get(key)
            if pending is None:
                mine: cf.Future[V] = cf.Future()
                self._making[key] = mine
        if pending is not None:
            return pending.result()
        try:
            value = make()
        except BaseException as exc:
            with self._lock:
                del self._making[key]
            mine.set_exception(exc)
            raise
        with self._lock:
            del self._making[key]
            self._done[key] = value
            while len(self._done) > self.size:
                self._done.popitem(last=False)
        mine.set_result(value)
        return value

    def peek(self, key: K) -> V | None:
        """The kept value of ``key`` (None when it is not kept), without making it."""
        with self._lock:
            return self._done.get(key)

    def forget(self, keep: Callable[[K], bool]) -> None:
        """Drop every kept value whose key ``keep`` refuses."""
        with self._lock:
            for key in [k for k in self._done if not keep(k)]:
                del self._done[key]

    def __len__(self) -> int:
        with self._lock:
            return len(self._done)
