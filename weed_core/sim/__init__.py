"""The mission simulator: closed loop of robot, sensors, estimator and executive.

``run`` and ``RunResult`` are loaded on first use: the sample types in
:mod:`weed_core.sim.recorder` are imported by the navigation code that the runner itself uses.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from weed_core.sim.result import RunResult
    from weed_core.sim.runner import effective_config, run

__all__ = ["RunResult", "effective_config", "run"]


def __getattr__(name: str) -> Any:
    if name == "RunResult":
        from weed_core.sim.result import RunResult

        return RunResult
    if name in ("run", "effective_config"):
        from weed_core.sim import runner

        return getattr(runner, name)
    raise AttributeError(f"module 'weed_core.sim' has no attribute {name!r}")
