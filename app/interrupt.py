"""Ctrl-C for a command whose work runs in a thread: the first one cancels, nothing can wedge.

The obvious way, catching ``KeyboardInterrupt`` around ``Event.wait`` in the main thread, hangs
now and then: Python raises ``KeyboardInterrupt`` at whichever bytecode the main thread is at
when the signal is handled, and when that is inside ``threading.Condition.__enter__`` right
after its lock was taken, the exception leaves the lock held. The next ``wait`` in the main
thread and the worker's ``Event.set`` then both block on it for ever, printing nothing. The
window is a few instructions each poll, so it shows only on a loaded machine (issue 11).

So while the work runs, SIGINT gets a handler that only counts: no exception is ever raised
inside a lock, and the handler takes no lock itself (a second Ctrl-C may arrive while it runs).
The main thread polls the count and sets the work's ``cancel`` event from ordinary code.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable
from types import FrameType
from typing import Generic, TypeVar, cast

T = TypeVar("T")

POLL_S = 0.05  # how often the main thread looks at the count of Ctrl-C, s


class _Outcome(Generic[T]):
    """What the work returned or raised, handed from its thread to the main thread."""

    def __init__(self) -> None:
        self.value: T | None = None
        self.error: BaseException | None = None


class _Counter:
    """A SIGINT handler that counts and returns: safe at any instruction of the main thread."""

    def __init__(self) -> None:
        self.count = 0

    def __call__(self, signum: int, frame: FrameType | None) -> None:
        """Count one Ctrl-C (an int increment: no lock, no allocation that could fail)."""
        self.count += 1


class Interrupted(KeyboardInterrupt):
    """A second Ctrl-C: the user does not want to wait for the cancelled work's summary."""


def run_cancellable(
    work: Callable[[], T], cancel: threading.Event, *, name: str = "weed-work"
) -> tuple[T, bool]:
    """Run ``work`` in a thread until it returns; a Ctrl-C sets ``cancel``.

    Returns the work's value and whether Ctrl-C was pressed; what the work raises is raised
    here. ``work`` must return soon after ``cancel`` is set (with what it has so far). A second
    Ctrl-C raises :class:`Interrupted` without waiting; the thread is a daemon, so the process
    can still exit. Off the main thread, or when SIGINT is ignored (``nohup``, a background
    job), the handler is left as it is.
    """
    outcome: _Outcome[T] = _Outcome()
    finished = threading.Event()

    def target() -> None:
        try:
            outcome.value = work()
        except BaseException as exc:  # handed to the main thread, which raises it
            outcome.error = exc
        finally:
            finished.set()

    counter = _Counter()
    installed, previous = False, signal.getsignal(signal.SIGINT)
    if threading.current_thread() is threading.main_thread() and previous is not signal.SIG_IGN:
        # Installed before the thread starts: no instant exists where a Ctrl-C raises.
        signal.signal(signal.SIGINT, counter)
        installed = True
    try:
        thread = threading.Thread(target=target, name=name, daemon=True)
        thread.start()
        while not finished.wait(POLL_S):
            if counter.count and not cancel.is_set():
                cancel.set()
            if counter.count > 1:
                raise Interrupted()
        thread.join()
    finally:
        if installed:  # None: a handler not set from Python; the default is the nearest
            signal.signal(signal.SIGINT, signal.SIG_DFL if previous is None else previous)
    if outcome.error is not None:
        raise outcome.error
    return cast(T, outcome.value), counter.count > 0
