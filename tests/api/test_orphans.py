"""No worker process outlives a killed server (its parse and simulation pools)."""

from __future__ import annotations

import contextlib
import os
import signal
import time
from pathlib import Path

import pytest
from api_server import start_server


def _children(pid: int) -> set[int]:
    """The direct children of ``pid`` (Linux /proc)."""
    out: set[int] = set()
    for task in Path(f"/proc/{pid}/task").glob("*"):
        with contextlib.suppress(OSError):  # the task ended meanwhile
            out.update(int(c) for c in (task / "children").read_text().split())
    return out


def _descendants(pid: int) -> set[int]:
    found, todo = set(), [pid]
    while todo:
        for child in _children(todo.pop()):
            if child not in found:
                found.add(child)
                todo.append(child)
    return found


def _alive(pid: int) -> bool:
    """Whether ``pid`` still runs (a zombie waiting for its reaper has ended)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="needs Linux /proc")
def test_a_killed_server_leaves_no_worker_processes_behind(tmp_path: Path) -> None:
    srv = start_server(tmp_path / "data", {"WEED_WORKERS": "2", "WEED_PARSE_WORKERS": "2"})
    try:
        # Both pools start their workers when the server starts: 2 parsers, 2 simulators.
        deadline = time.monotonic() + 60
        workers: set[int] = set()
        while time.monotonic() < deadline:
            workers = _descendants(srv.proc.pid)
            if len(workers) >= 4:
                break
            time.sleep(0.2)
        assert len(workers) >= 4, f"only {len(workers)} worker processes started"
        time.sleep(1.0)  # let the last ones finish importing
        workers = _descendants(srv.proc.pid)
        os.kill(srv.proc.pid, signal.SIGKILL)  # as a crash or the OOM killer would
        srv.proc.wait(timeout=10)
        deadline = time.monotonic() + 15
        while time.monotonic() < deadline and any(_alive(p) for p in workers):
            time.sleep(0.2)
        left = sorted(p for p in workers if _alive(p))
        for p in left:  # do not leave them to the rest of the suite either
            os.kill(p, signal.SIGKILL)
        assert not left, f"{len(left)} of {len(workers)} worker processes outlived the server"
    finally:
        srv.stop(kill=True)
