"""Request and response shapes of the campaign routes, for validation and the OpenAPI document."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, StringConstraints

CampaignStatus = Literal["queued", "running", "completed", "cancelled", "interrupted", "failed"]

VaryText = Annotated[str, StringConstraints(min_length=1, max_length=500)]
MAX_VARY = 16  # varied keys per campaign: more than a person can read in a sensitivity table


class CampaignRequest(BaseModel):
    """What a new campaign specifies."""

    # Strict: "3" or 3.0 is not a run count; the schema says integer.
    model_config = ConfigDict(extra="forbid", strict=True)

    runs: int = Field(ge=1, description="how many runs (the server's limit applies)")
    seed: int = Field(0, ge=0, lt=2**62, description="run i uses seed + i")
    vary: list[VaryText] = Field(
        default_factory=list,
        max_length=MAX_VARY,
        description=(
            'varied parameters as "KEY=SPEC" strings, the CLI\'s --vary: "robot.gps.sigma_m=0.5:3"'
            ' (uniform), "speed_profile=conservative,maximum" (choice), "world.unknown_obstacles=2"'
            " (one value)"
        ),
        examples=[["settings.progress.time_allowance_s=20:90", "world.unknown_obstacles=0,2"]],
    )


class CampaignCreated(BaseModel):
    """The answer to a new campaign."""

    id: str
    status: CampaignStatus
    mission_id: str
    runs: int


class CampaignProgress(BaseModel):
    """How far a campaign is."""

    done: int = Field(description="runs finished (completed, failed or error)")
    runs: int
    fraction: float = Field(description="done / runs, 0..1")
    succeeded: int = Field(description="runs that completed the mission")
    success_rate: float | None = Field(description="succeeded / done so far; null before any")
    elapsed_s: float = Field(description="wall time since the campaign started, s")
    eta_s: float | None = Field(description="estimated wall time left, s; null when unknown")


class CampaignOut(BaseModel):
    """A campaign: its spec, state, progress and (once ended) its summary."""

    id: str
    mission_id: str
    mission_revision: int
    name: str = Field(description="the mission's name when the campaign started")
    status: CampaignStatus
    runs: int
    seed: int
    vary: list[str]
    engine: str = Field(description="local or dask; empty until it starts")
    created_at: str
    started_at: str | None
    finished_at: str | None
    error: str | None
    progress: CampaignProgress
    summary: dict[str, Any] | None = Field(
        description=(
            "the weed campaign --json object (runs, success_rate, success_ci95, outcomes,"
            " sim_time_s, within_budget_rate, route_switch_rate, targets, engine, wall_time_s,"
            " runs_per_s, sensitivity; with world.random_targets also targets_identified_mean,"
            " targets_identified_p10, targets_drawn_mean); while running, the summary of the"
            " runs so far (at most 2 s old; null before the first run)"
        )
    )


class CampaignRunOut(BaseModel):
    """One finished run of a campaign."""

    model_config = ConfigDict(extra="allow")

    index: int
    seed: int
    status: Literal["completed", "failed", "error"]
    reason: str | None
    sim_time_s: float
    distance_m: float
    route_switches: int
    targets_identified: list[str]
    peak_driver_c: float
    derated_s: float
    within_budget: bool = Field(
        description="completed with the reserve left: by (1 - budget_reserve_fraction) of this"
        " run's own time budget"
    )
    time_budget_s: float | None = Field(
        None, description="this run's time budget, s (varied with settings.time_budget_s)"
    )
    end_lon: float | None
    end_lat: float | None
    params: dict[str, int | float | str] = Field(
        description="the value of each varied key (a whole-number key: an integer)"
    )
    seq: int | None = Field(
        None, description="the order rows were stored in: `?after=seq` gives those stored since"
    )


class CancelOut(BaseModel):
    """The answer to a cancel."""

    id: str
    status: Literal["cancelling"]


class ReplayRunOut(BaseModel):
    """The ordinary run that re-simulates one campaign run with its MCAP log."""

    id: str = Field(description="the new run's id: follow it with /api/runs/{id}")
    status: Literal["queued"]
    mission_id: str
    seed: int
    campaign_id: str
    index: int


class FailureProperties(BaseModel):
    """Why and when a failed run ended."""

    role: Literal["failure"]
    index: int
    seed: int
    status: str
    reason: str | None
    sim_time_s: float


class FailureGeometry(BaseModel):
    """A GeoJSON point, [lon, lat]."""

    type: Literal["Point"]
    coordinates: list[float]


class FailureFeature(BaseModel):
    """Where one failed run ended."""

    type: Literal["Feature"]
    geometry: FailureGeometry
    properties: FailureProperties


class FailureCollection(BaseModel):
    """GeoJSON: where the failed runs ended, with their reason (``properties.role`` ``failure``)."""

    type: Literal["FeatureCollection"]
    features: list[FailureFeature]
    unlocated: int = Field(description="failed runs that ended with no known position")
