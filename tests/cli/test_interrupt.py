"""``app.interrupt.run_cancellable``: Ctrl-C cancels the work at any instant and never wedges."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest

from app.interrupt import Interrupted, run_cancellable

PROBE = Path(__file__).with_name("ctrl_c_probe.py")


def _probe(mode: str, first: int, last: int) -> dict[str, int | None]:
    """Run the SIGINT-at-every-instant probe on one wait loop; return its report."""
    done = subprocess.run(
        [sys.executable, str(PROBE), mode, str(first), str(last)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.stdout, done.stderr
    report: dict[str, int | None] = json.loads(done.stdout)
    return report


def test_ctrl_c_at_any_instant_of_the_wait_cancels_and_never_wedges() -> None:
    # 60 profile events span three turns of the wait loop, so every instruction boundary of a
    # turn gets its Ctrl-C: the lock inside Event.wait, the poll, the count, the cancel.
    report = _probe("counting", 1, 60)
    assert report == {"checked": 60, "hung_at": None, "escaped_at": None, "not_cancelled_at": None}


def test_the_probe_finds_the_wedge_of_the_loop_weed_campaign_had() -> None:
    # The old loop caught KeyboardInterrupt around Event.wait: raised just after
    # Condition.__enter__ took its lock, it leaves the lock held and both threads block on it
    # (the full suite's "no exit 30 s after Ctrl-C, nothing on stderr" could be this too).
    report = _probe("naive", 1, 60)
    assert report["hung_at"] is not None and report["hung_at"] <= 10


@pytest.fixture
def terminal_sigint() -> Iterator[None]:
    """SIGINT at Python's default for the test, as a terminal gives it, then put back."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def _ctrl_c_after(seconds: float) -> threading.Timer:
    """SIGINT this process after ``seconds`` (from another thread, as a terminal would)."""
    timer = threading.Timer(seconds, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    return timer


@pytest.mark.usefixtures("terminal_sigint")
def test_ctrl_c_cancels_and_returns_what_the_work_had_then_restores_the_handler() -> None:
    cancel = threading.Event()

    def work() -> str:
        assert cancel.wait(10.0)
        return "partial"

    _ctrl_c_after(0.2)
    assert run_cancellable(work, cancel) == ("partial", True)
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


@pytest.mark.usefixtures("terminal_sigint")
def test_without_ctrl_c_the_work_runs_to_its_end() -> None:
    cancel = threading.Event()
    assert run_cancellable(lambda: 42, cancel) == (42, False)
    assert not cancel.is_set()


@pytest.mark.usefixtures("terminal_sigint")
def test_a_second_ctrl_c_stops_without_waiting_for_the_work() -> None:
    cancel, release = threading.Event(), threading.Event()

    def stubborn() -> str:  # does not look at cancel
        release.wait(10.0)
        return "late"

    _ctrl_c_after(0.2)
    _ctrl_c_after(0.5)  # apart: two pending SIGINTs would merge into one
    try:
        with pytest.raises(Interrupted):
            run_cancellable(stubborn, cancel)
        assert cancel.is_set()
    finally:
        release.set()
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


@pytest.mark.usefixtures("terminal_sigint")
def test_what_the_work_raises_is_raised_to_the_caller() -> None:
    def broken() -> None:
        raise ValueError("no such mission")

    with pytest.raises(ValueError, match="no such mission"):
        run_cancellable(broken, threading.Event())


def test_an_ignored_sigint_stays_ignored() -> None:
    # A background job of a script (SIGINT ignored, POSIX) must not be stopped by Ctrl-C.
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        cancel = threading.Event()

        def work() -> bool:
            return cancel.wait(0.6)

        _ctrl_c_after(0.2)
        assert run_cancellable(work, cancel) == (False, False)
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, previous)
