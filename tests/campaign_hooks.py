"""Test-only campaign tasks, importable by the engines' worker processes.

Each has the signature of :func:`weed_core.campaign.simulate_run`; the engines accept one in
place of it so a test can make a worker die or a run take long, on purpose.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

from weed_core.campaign import CampaignSpec, RunRow, simulate_run

DIE_AT = 3  # the run index whose worker dies


def die_at_three(mission_json: str, spec: CampaignSpec, index: int) -> RunRow:
    """Kill the worker (no cleanup, like a segfault or the OOM killer) on run 3, every time."""
    if index == DIE_AT:
        os._exit(7)
    return simulate_run(mission_json, spec, index)


def die_once(marker: str, mission_json: str, spec: CampaignSpec, index: int) -> RunRow:
    """Kill the worker on run 3 the first time only (``marker`` remembers it across workers)."""
    if index == DIE_AT and not Path(marker).exists():
        Path(marker).write_text(str(os.getpid()))
        os._exit(9)
    return simulate_run(mission_json, spec, index)


def sleepy(mission_json: str, spec: CampaignSpec, index: int) -> RunRow:
    """Take ``index`` seconds, then return a small completed row (no simulation)."""
    time.sleep(float(index))
    return RunRow(index=index, seed=spec.seed + index, status="completed", reason=None)


def raising(mission_json: str, spec: CampaignSpec, index: int) -> RunRow:
    """Raise on every odd run."""
    if index % 2:
        raise RuntimeError(f"broken run {index}")
    return RunRow(index=index, seed=spec.seed + index, status="completed", reason=None)


def whose(mission_json: str, spec: CampaignSpec, index: int) -> RunRow:
    """Return a completed row whose reason is the worker's pid (no simulation)."""
    time.sleep(0.2)
    return RunRow(index=index, seed=spec.seed + index, status="completed", reason=str(os.getpid()))


def die_counting(folder: str, mission_json: str, spec: CampaignSpec, index: int) -> RunRow:
    """Leave one file per attempt of a run in ``folder``, then kill the worker on run 3."""
    Path(folder, f"run-{index}-pid-{os.getpid()}-{time.monotonic_ns()}").touch()
    if index == DIE_AT:
        os._exit(7)
    return simulate_run(mission_json, spec, index)


def attempts_of(folder: str, index: int) -> int:
    """How many times run ``index`` was started (files left by :func:`die_counting`)."""
    return len(list(Path(folder).glob(f"run-{index}-pid-*")))


def pools(mission_json: str, spec: CampaignSpec, index: int) -> RunRow:
    """Return a row whose reason is the worker's BLAS/OpenMP thread settings and thread count."""
    import numpy as np

    np.ones((64, 64)) @ np.ones((64, 64))  # let a BLAS pool start, if one would
    names = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
    threads = len(os.listdir(f"/proc/{os.getpid()}/task"))
    reason = ",".join(os.environ.get(n, "-") for n in names) + f";{threads}"
    return RunRow(index=index, seed=spec.seed + index, status="completed", reason=reason)


def stamped(
    folder: str, die_at: int, hold_s: float, mission_json: str, spec: CampaignSpec, index: int
) -> RunRow:
    """Leave a file per attempt saying when it ran; kill the worker on run ``die_at``.

    Every other run holds its thread for ``hold_s`` seconds (no simulation), so a run started
    next to it on the same worker is certain to have company; the file is named as
    :func:`die_counting`'s and holds ``start end`` (``time.monotonic``, one clock for every
    process of the machine).
    """
    path = Path(folder, f"run-{index}-pid-{os.getpid()}-{time.monotonic_ns()}")
    start = time.monotonic()
    path.write_text(f"{start!r}")
    if index == die_at:
        os._exit(7)
    time.sleep(hold_s)
    path.write_text(f"{start!r} {time.monotonic()!r}")
    return RunRow(index=index, seed=spec.seed + index, status="completed", reason=None)


def most_at_once(folder: str) -> int:
    """The most runs of :func:`stamped` that were running at one instant."""
    events: list[tuple[float, int]] = []
    for p in Path(folder).glob("run-*-pid-*"):
        times = [float(x) for x in p.read_text().split()]
        if len(times) == 2:
            events += [(times[0], 1), (times[1], -1)]
    peak = now = 0
    for _, step in sorted(events):  # an end sorts before a start at the same instant
        now += step
        peak = max(peak, now)
    return peak
