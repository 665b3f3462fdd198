"""The mission simulator: closed loop of robot, sensors, estimator and executive."""

from weed_core.sim.result import RunResult
from weed_core.sim.runner import effective_config, run

__all__ = ["RunResult", "effective_config", "run"]
