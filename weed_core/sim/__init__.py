"""The mission simulator: closed loop of robot, sensors, estimator and executive.

The sample and event types it streams live in the leaf module :mod:`weed_core.records`
(re-exported by :mod:`weed_core.sim.recorder`), so the navigation and robot code the runner
uses never import this package back.
"""

from __future__ import annotations

from weed_core.sim.result import RunResult
from weed_core.sim.runner import effective_config, run

__all__ = ["RunResult", "effective_config", "run"]
