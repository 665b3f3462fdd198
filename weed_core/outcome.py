"""A run's outcome: what happened to the mission, apart from how its job went.

A job (a run of the web service) is queued, then running, then it ends: the simulation ran to
its end, the job itself broke, it was cancelled, the service stopped under it, or the run was
imported. That says nothing of the mission: a simulation that ran to its end may well have
left the robot disabled on a bank. The mission's outcome is one of

- ``completed``: the mission's summary says completed;
- ``failed/<reason>``: it failed (``blocked``, ``budget``, ``overheated``, ``disabled``, ...);
- ``error``: the job broke, so the mission has no outcome of its own;
- ``cancelled`` / ``interrupted``: stopped before the mission ended;

or None while the job is queued or running and for a log that carries no mission summary (a
robot's own GPS log). The keys are a campaign's ``outcomes`` keys, so a run reads the same in
the Run tab, in a campaign's table and in its outcome counts; :func:`outcome_text` is how a
person reads them ("failed: disabled").

>>> outcome_of("completed", {"status": "failed", "reason": "disabled"})
'failed/disabled'
>>> outcome_text("failed/disabled")
'failed: disabled'
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

COMPLETED = "completed"
ACTIVE_JOB_STATUSES = frozenset({"queued", "running"})
STOPPED = frozenset({"cancelled", "interrupted"})


def mission_outcome(status: str, reason: str | None) -> str:
    """Return ``completed``, ``failed/<reason>`` or the status itself (``error``)."""
    if status == COMPLETED:
        return COMPLETED
    if status == "failed":
        if reason == "cancelled":
            return "cancelled"
        return f"failed/{reason}" if reason else "failed"
    return status


def outcome_of(job_status: str, summary: Mapping[str, Any] | None) -> str | None:
    """Return the mission's outcome of a run from its job status and its summary."""
    if job_status in ACTIVE_JOB_STATUSES:
        return None
    if job_status in STOPPED:
        return job_status
    if job_status == "failed":  # the job broke (an exception, a worker that died)
        return "error"
    status = (summary or {}).get("status")
    if status not in (COMPLETED, "failed"):
        return None
    reason = (summary or {}).get("reason")
    return mission_outcome(str(status), None if reason is None else str(reason))


def outcome_text(outcome: str | None) -> str:
    """Return an outcome as a person reads it: ``failed/blocked`` -> ``failed: blocked``."""
    if outcome is None:
        return "no outcome"
    head, sep, reason = outcome.partition("/")
    return f"{head}: {reason}" if sep else head


def is_success(outcome: str | None) -> bool:
    """Whether the outcome is a mission completed (the only success)."""
    return outcome == COMPLETED
