"""Response shapes, for the OpenAPI document (the hot endpoints send pre-serialized bytes)."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, Field

from weed_core.mission import Mission

RunStatus = Literal[
    "queued", "running", "completed", "failed", "cancelled", "interrupted", "imported"
]


class MissionSummary(BaseModel):
    """One row of the mission list."""

    id: str
    name: str
    revision: int
    updated_at: str = Field(description="ISO 8601 UTC")
    route_count: int
    waypoint_count: int


class CheckWarning(BaseModel):
    """A planner warning, located on the map when it has a position."""

    item: str
    field: str
    message: str
    lat: float | None = None
    lon: float | None = None


class Checks(BaseModel):
    """The planner checks of a mission."""

    warnings: list[CheckWarning]
    available: bool = Field(description="false while the checks module is not installed")


class Change(BaseModel):
    """One thing an import changed, dropped or interpreted, and where in the file."""

    kind: Literal["changed", "dropped", "interpreted"]
    where: str = Field(description="the file's own location, e.g. mission.cruiseSpeed")
    message: str


class MissionOut(BaseModel):
    """A mission revision with its checks and estimate; the ETag header names the revision."""

    id: str
    revision: int
    updated_at: str
    mission: Mission
    checks: Checks
    estimate: dict[str, Any] | None
    format: str | None = Field(None, description="imports only: the format that was read")
    notes: list[str] | None = Field(
        None, description="imports only: what the import changed, dropped or interpreted, as text"
    )
    changes: list[Change] | None = Field(
        None, description="imports only: the same list as notes, as objects"
    )


class Problem(BaseModel):
    """Where an input is wrong."""

    file: str
    item: str
    field: str
    message: str
