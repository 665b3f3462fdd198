"""A campaign task for bench_campaign.py: the real run, plus the CPU time of its simulation.

Each worker wraps ``weed_core.sim.runner.run`` once and adds up the CPU seconds spent inside it;
after every run it writes its running total to ``FOLDER/<pid>``. The bench then splits a
campaign's CPU into the simulations themselves (what a bare ``sim.run`` costs) and everything
else (spawn, imports, mission transfer, preparing the run, the row, aggregation), measured in
the same processes at the same moment, so machine noise cancels out of the ratio.
"""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any

from weed_core.campaign import CampaignSpec, RunRow, simulate_run

_sim_cpu_s = [0.0]


def _wrap_run() -> None:
    """Replace the simulator's entry point in this worker with a timed one (once)."""
    import weed_core.sim.runner as runner

    if getattr(runner.run, "probed", False):
        return
    inner = runner.run

    def timed(*args: Any, **kwargs: Any) -> Any:
        c0 = time.process_time()
        try:
            return inner(*args, **kwargs)
        finally:
            _sim_cpu_s[0] += time.process_time() - c0

    timed.probed = True  # type: ignore[attr-defined]
    runner.run = timed  # type: ignore[assignment]


def probed(folder: str, mission_json: str, spec: CampaignSpec, index: int) -> RunRow:
    """Simulate run ``index`` as the campaign would, and record this worker's simulation CPU."""
    _wrap_run()
    row = simulate_run(mission_json, spec, index)
    Path(folder, str(os.getpid())).write_text(repr(_sim_cpu_s[0]))
    return row


def sim_cpu_s(folder: str) -> float:
    """The CPU seconds all workers spent inside ``sim.run`` (their last totals, added)."""
    return sum(float(p.read_text()) for p in Path(folder).iterdir())
