"""The reconnaissance planner: where to look, how to get there, which backups (no web stack).

Entry point: :func:`plan_mission` (mission, :class:`PlanOptions`, ``progress``, ``cancel``) ->
:class:`PlanResult` with candidate plans, the chosen one marked; bad input raises
:class:`PlanError` naming the item and field, a set cancel flag :class:`PlanCancelled`.
"""

from weed_core.planner.errors import PlanCancelled, PlanError
from weed_core.planner.plan import plan_mission, with_evaluation
from weed_core.planner.result import (
    BackupInfo,
    CancelFlag,
    PlanCandidate,
    PlanOptions,
    PlanResult,
    ProgressFn,
)

__all__ = [
    "BackupInfo",
    "CancelFlag",
    "PlanCancelled",
    "PlanCandidate",
    "PlanError",
    "PlanOptions",
    "PlanResult",
    "ProgressFn",
    "plan_mission",
    "with_evaluation",
]
