"""Worker processes for heavy parsing, behind a bounded wait: the event loop only moves bytes.

Threads were not enough: decoding, validating and serializing a 10,000-obstacle mission run
in Rust and C (pydantic-core, ``json``, ``re``) holding the GIL for 0.1-0.6 s at a time, and
``/api/health`` waited for each. The work runs in a few spawned processes instead; what
crosses back is strings and numbers (cheap to unpickle). At most ``workers + waiting``
requests are in the pool at once; beyond that the answer is 503 with ``Retry-After``.
"""

from __future__ import annotations

import asyncio
import multiprocessing as mp
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Any, TypeVar

from app.errors import ApiError
from app.orphans import exit_with_parent

T = TypeVar("T")


def _ready() -> bool:
    """A no-op the pool runs once per worker at start, so the imports are done before use."""
    import app.bodies  # noqa: F401  (what the real tasks need)

    return True


class ParsePool:
    """``workers`` processes for heavy parsing, with at most ``waiting`` requests queued.

    ``context``, ``max_tasks_per_child``, ``initializer`` and ``initargs`` are those of
    :class:`~concurrent.futures.ProcessPoolExecutor` (:mod:`app.importpool` uses them for a
    fresh, limited process per import).
    """

    def __init__(
        self,
        workers: int = 2,
        waiting: int = 16,
        *,
        context: Any = None,
        max_tasks_per_child: int | None = None,
        initializer: Callable[..., object] = exit_with_parent,
        initargs: tuple[Any, ...] = (),
    ) -> None:
        self._workers = workers
        self._capacity = workers + waiting
        self._busy = 0
        # Spawned, not forked: the server has threads (SQLite, the job runner) by now.
        self._context = context or mp.get_context("spawn")
        self._max_tasks = max_tasks_per_child
        self._init, self._initargs = initializer, initargs
        self._pool = self._new_pool()

    def _new_pool(self) -> ProcessPoolExecutor:
        # Each worker ends when the server does, even when the server is killed.
        return ProcessPoolExecutor(
            self._workers,
            mp_context=self._context,
            initializer=self._init,
            initargs=self._initargs,
            max_tasks_per_child=self._max_tasks,
        )

    def broken(self) -> ApiError:
        """The answer when a worker died under a request (the kernel's OOM killer, say)."""
        return ApiError(
            503,
            "the upload stopped its parser; try again, or send a smaller file",
            headers={"Retry-After": "2"},
        )

    def warm(self) -> None:
        """Start the workers now instead of at the first upload."""
        for _ in range(self._workers):
            self._pool.submit(_ready)

    async def run(self, fn: Callable[..., T], *args: Any) -> T:
        """Run ``fn(*args)`` in a worker; 503 when too many requests already wait for one."""
        if self._busy >= self._capacity:
            raise ApiError(
                503,
                f"the server is parsing {self._busy} uploads; try again in a few seconds",
                headers={"Retry-After": "2"},
            )
        self._busy += 1  # the event loop is the only writer: no lock needed
        try:
            pool = self._pool
            future = pool.submit(fn, *args)
            return await asyncio.wrap_future(future)
        except BrokenProcessPool:
            # A worker died (the kernel's OOM killer, say): a fresh pool for the next upload.
            if self._pool is pool:
                self._pool = self._new_pool()
            raise self.broken() from None
        finally:
            self._busy -= 1

    def close(self) -> None:
        """Stop the workers once the work in hand is done."""
        self._pool.shutdown(wait=False, cancel_futures=True)
