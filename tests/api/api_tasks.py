"""A job for testing the run machinery apart from the simulator: it paces itself in a worker.

Its length comes from the mission: ``time_budget_s / 1000`` seconds of wall time, in steps
that report progress and honour cancel, as the simulator does. It reports the worker's pid so
a test can show the job ran outside the server process.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from typing import Any


def paced(
    spec: dict[str, Any], progress: Callable[[float, float], None], cancel: Callable[[], bool]
) -> dict[str, Any]:
    """Sleep through the mission's budget / 1000 in 20 ms steps."""
    budget_s = float(spec["mission"]["settings"]["time_budget_s"])
    wall_s = budget_s / 1000.0
    steps = max(1, int(wall_s / 0.02))
    for i in range(steps):
        if cancel():
            return {"status": "cancelled", "sim_time_s": budget_s * i / steps}
        time.sleep(wall_s / steps)
        progress((i + 1) / steps, budget_s * (i + 1) / steps)
    if spec["mission"]["name"] == "explode":
        raise RuntimeError("the task failed on purpose")
    return {
        "status": "completed",
        "sim_time_s": budget_s,
        "seed": spec["seed"],
        "worker_pid": os.getpid(),
    }
