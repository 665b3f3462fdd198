"""Ctrl-C at each instruction boundary of a wait loop: does the loop still end, and cancel?

Run by ``test_interrupt.py`` as ``python ctrl_c_probe.py counting|naive FIRST LAST``. For every k
in FIRST..LAST it runs a work thread that returns once cancelled, while the main thread waits
for it with the chosen loop, and raises SIGINT at the k-th profile event (call, return, C call,
C return) of the main thread, counted from its first ``Event.wait`` with a timeout: a
deterministic stand-in for a Ctrl-C that lands anywhere in the loop, as on a loaded machine one
eventually does.

``counting`` is :func:`app.interrupt.run_cancellable`; ``naive`` is the loop ``weed campaign``
had before issue 11 (``KeyboardInterrupt`` caught around ``Event.wait``). Prints one JSON
object: ``{"checked": n, "hung_at": k, "escaped_at": k, "not_cancelled_at": k}`` (each None when
no k did that); a hang is declared after 3 s and ends the probe.
"""

from __future__ import annotations

import json
import os
import signal
import sys
import threading
from collections.abc import Callable
from pathlib import Path
from types import FrameType
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from app.interrupt import run_cancellable

Waiter = Callable[[Callable[[], str], threading.Event], tuple[str, bool]]


def naive(work: Callable[[], str], cancel: threading.Event) -> tuple[str, bool]:
    """Wait for ``work`` as app/commands/campaign.py did before issue 11."""
    finished = threading.Event()
    result: dict[str, str] = {}

    def target() -> None:
        result["value"] = work()
        finished.set()

    threading.Thread(target=target, daemon=True).start()
    interrupted = False
    while not finished.is_set():
        try:
            finished.wait(0.2)
        except KeyboardInterrupt:
            interrupted = True
            cancel.set()
    return result["value"], interrupted


def counting(work: Callable[[], str], cancel: threading.Event) -> tuple[str, bool]:
    """Wait for ``work`` with the product's loop."""
    return run_cancellable(work, cancel)


def one(k: int, waiter: Waiter) -> str:
    """Run one trial with SIGINT at event k; return ok, escaped or not_cancelled."""
    cancel = threading.Event()
    seen = [0]
    started = [False]

    def work() -> str:
        cancel.wait()
        return "done"

    def profile(frame: FrameType, event: str, arg: Any) -> None:
        if not started[0]:
            # The loop's wait has a timeout (Thread.start waits on an Event without one).
            started[0] = event == "call" and frame.f_code is threading.Event.wait.__code__
            started[0] = started[0] and frame.f_locals.get("timeout") is not None
        if started[0]:
            seen[0] += 1
            if seen[0] == k:
                sys.setprofile(None)
                signal.raise_signal(signal.SIGINT)

    sys.setprofile(profile)
    try:
        value, interrupted = waiter(work, cancel)
    except BaseException:  # KeyboardInterrupt, or what it broke (a lock released twice)
        return "escaped"
    finally:
        sys.setprofile(None)
    return "ok" if value == "done" and interrupted else "not_cancelled"


def main() -> None:
    """Sweep k and print what happened as JSON."""
    mode, first, last = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    waiter: Waiter = counting if mode == "counting" else naive
    # As a terminal starts a command: a suite run as a background job has SIGINT ignored.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    report: dict[str, int | None] = {"hung_at": None, "escaped_at": None, "not_cancelled_at": None}
    for k in range(first, last + 1):
        watchdog = threading.Timer(3.0, lambda k=k: _hung(report, k, first))
        watchdog.daemon = True
        watchdog.start()
        outcome = one(k, waiter)
        watchdog.cancel()
        if outcome != "ok" and report[f"{outcome}_at"] is None:
            report[f"{outcome}_at"] = k
    print(json.dumps({"checked": last - first + 1, **report}), flush=True)


def _hung(report: dict[str, int | None], k: int, first: int) -> None:
    """Report a wedged main thread and end the probe (it can not be unwedged)."""
    print(json.dumps({"checked": k - first + 1, **report, "hung_at": k}), flush=True)
    os._exit(3)


if __name__ == "__main__":
    main()
