"""Request and response shapes of the plan routes, for validation and the OpenAPI document.

The request is ``weed plan``'s options as JSON, under the same names (``--scan-points`` is
``scan_points``); the bounds are the planner's own (weed_core.planner.plan), so a value the
planner would refuse is refused here, before a process starts, naming the field.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from weed_core.planner.plan import MAX_BACKUPS, MAX_CANDIDATE_PLANS, MAX_SCAN_POINTS

PlanStatus = Literal["queued", "running", "completed", "cancelled", "interrupted", "failed"]
MAX_EVALUATE_RUNS = 200  # per candidate: a plan job is meant to take minutes at most
MAX_BUDGET_S = 7 * 24 * 3600.0


class PlanRequest(BaseModel):
    """What a new plan asks for: ``weed plan``'s options (null or absent: the mission's own)."""

    # Strict: "3" or 3.0 is not a count; the schema says integer.
    model_config = ConfigDict(extra="forbid", strict=True)

    target: Literal["ied", "person", "vehicle"] | None = Field(
        None, description="the class to identify (--target); null: the survey's"
    )
    budget: float | None = Field(
        None, gt=0, le=MAX_BUDGET_S, description="time budget, s (--budget); null: the mission's"
    )
    reserve: float | None = Field(
        None, ge=0, lt=1, description="share of the budget left unused (--reserve)"
    )
    backups: int = Field(2, ge=0, le=MAX_BACKUPS, description="backup routes (--backups)")
    candidates: int = Field(
        3, ge=1, le=MAX_CANDIDATE_PLANS, description="candidate plans made (--candidates)"
    )
    scan_points: int = Field(
        300, ge=1, le=MAX_SCAN_POINTS, description="candidate scan points (--scan-points)"
    )
    evaluate: int = Field(
        0,
        ge=0,
        le=MAX_EVALUATE_RUNS,
        description="campaign runs per candidate with random targets (--evaluate); 0: none",
    )
    seed: int = Field(0, ge=0, lt=2**31, description="solver and campaign seed (--seed)")


class PlanCreated(BaseModel):
    """The answer to a new plan."""

    id: str
    status: PlanStatus
    mission_id: str
    mission_revision: int


class PlanBackup(BaseModel):
    """One generated backup route."""

    id: str
    overlap: float = Field(description="share of the backup's length inside the primary's corridor")
    reason: str | None = None
    rejoins_at: int | None = None
    detour_m: float | None = None
    detour_overlap: float | None = Field(
        default=None,
        description="share of the detour (leaving the primary to rejoining it) inside the "
        "corridor of the stretch it replaces",
    )


class PlanCandidateOut(BaseModel):
    """One candidate plan: the figures of ``weed plan --json`` and its mission."""

    model_config = ConfigDict(extra="allow")

    label: str
    estimate_s: float = Field(description="the mission estimate of its primary route, s")
    coverage: float = Field(description="value covered / value total, 0..1")
    scan_points: int
    chosen: bool = Field(description="the one pre-selected (written by weed plan)")
    success_rate: float | None = Field(None, description="with evaluate: completed runs' share")
    success_ci95: list[float] | None = Field(None, description="its Wilson 95% interval")
    targets_identified_mean: float | None = None
    sim_time_p90_s: float | None = Field(None, description="p90 of completed runs' time, s")
    backups: list[PlanBackup] = Field(default_factory=list)
    mission: dict[str, Any] = Field(description="the candidate's mission (native JSON)")


class PlanOut(BaseModel):
    """A plan: its state and, once completed, the ``weed plan --json`` keys."""

    model_config = ConfigDict(extra="allow")

    id: str
    mission_id: str
    mission_revision: int = Field(description="the revision it was planned from")
    status: PlanStatus
    progress: float = Field(description="0..1")
    message: str = Field(description="the stage being worked on")
    options: dict[str, Any]
    created_at: str
    finished_at: str | None = None
    error: str | None = None
    accepted_revision: int | None = Field(None, description="the revision an accept made")
    estimate_s: float | None = None
    budget_s: float | None = None
    value_covered: float | None = None
    value_total: float | None = None
    coverage: float | None = None
    scan_points: int | None = None
    waypoints: int | None = None
    backups: list[PlanBackup] | None = None
    plan_time_s: float | None = None
    candidates: list[PlanCandidateOut] | None = None
    chosen: int | None = Field(None, description="index of the pre-selected candidate")
    candidate_points: list[dict[str, float]] | None = Field(
        None, description="the candidate scan points offered to the solver (lat, lon)"
    )


class AcceptRequest(BaseModel):
    """Which candidate becomes the mission's new revision."""

    model_config = ConfigDict(extra="forbid", strict=True)

    candidate: int = Field(ge=0, description="index into the plan's candidates")


class PlanCancelOut(BaseModel):
    """The answer to a cancel."""

    id: str
    status: Literal["cancelling"]
