"""Worker processes that end with the service: none outlives a killed server.

A pool worker (``concurrent.futures`` on a spawn context) that waits for work holds both ends
of its pool's queues, so it never sees the parent's end close: when the server is killed
(SIGKILL, the OOM killer, a crash), such a worker would wait forever and keep its memory. Each
worker calls :func:`exit_with_parent` first; a daemon thread then checks once a second whether
the process that started it is still its parent, and ends the worker when it is not.

An import worker's parent is not the server but the forkserver it was forked from, and that
forkserver ends only once its children have (each holds the pipe whose end it waits for): so
such a worker watches the server's process itself (:func:`exit_with_process`).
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


def exit_with_process(pid: int, started: float) -> None:
    """Start a check that ends this worker when process ``pid`` (started at ``started``) ends.

    ``started`` is the process's creation time (``psutil.Process(pid).create_time()``), so a
    new process that reuses the number is not taken for the server.
    """
    threading.Thread(
        target=_watch_process, args=(pid, started), name="weed-orphan-check", daemon=True
    ).start()


def server_identity() -> tuple[int, float]:
    """This process's (pid, creation time), for :func:`exit_with_process` in its workers."""
    import psutil

    return os.getpid(), psutil.Process().create_time()


def _watch_process(pid: int, started: float) -> None:
    import psutil

    while True:
        time.sleep(CHECK_INTERVAL_S)
        try:
            process = psutil.Process(pid)
            gone = process.create_time() != started or process.status() == psutil.STATUS_ZOMBIE
        except psutil.NoSuchProcess:
            gone = True
        if gone:
            os._exit(0)


def _watch(parent: int) -> None:
    while True:
        time.sleep(CHECK_INTERVAL_S)
        if os.getppid() != parent:  # re-parented: the server is gone
            os._exit(0)
