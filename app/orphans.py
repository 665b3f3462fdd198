"""Worker processes that end with the service: none outlives a killed server.

A pool worker (``concurrent.futures`` on a spawn context) that waits for work holds both ends
of its pool's queues, so it never sees the parent's end close: when the server is killed
(SIGKILL, the OOM killer, a crash), such a worker would wait forever and keep its memory. Each
worker calls :func:`exit_with_parent` first; a daemon thread then checks once a second whether
the process that started it is still its parent, and ends the worker when it is not.
"""

from __future__ import annotations

import os
import threading
import time

CHECK_INTERVAL_S = 1.0


def exit_with_parent() -> None:
    """Start the check in this (worker) process; usable as a pool's ``initializer``."""
    parent = os.getppid()
    threading.Thread(target=_watch, args=(parent,), name="weed-orphan-check", daemon=True).start()


def _watch(parent: int) -> None:
    while True:
        time.sleep(CHECK_INTERVAL_S)
        if os.getppid() != parent:  # re-parented: the server is gone
            os._exit(0)
