"""Service health and the browser's configuration."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Request, Response
from pydantic import BaseModel

from app.conditional import AnswerResponse
from app.deps import SettingsDep, get_jobs
from app.hotreads import health_answer
from app.settings import Settings
from weed_core.robot.config import RobotConfig
from weed_core.site import DEFAULT_ORIGIN_LAT, DEFAULT_ORIGIN_LON

router = APIRouter(prefix="/api", tags=["service"])


class HealthOut(BaseModel):
    """The body of ``GET /api/health`` (app.hotreads.health_payload), for the OpenAPI schema."""

    status: str
    version: str
    simulator_build: str
    runs_running: int
    queue: int


@router.get("/health", response_model=HealthOut)
async def health(request: Request) -> Response:
    """Say the service is up, with how many runs are simulating and waiting."""
    jobs = await get_jobs(request)  # no Depends on this hot path: see app.deps
    return AnswerResponse(health_answer(jobs.running, jobs.queued))


@router.get("/config")
async def config(request: Request, settings: SettingsDep) -> dict[str, Any]:
    """What the browser needs to know: imagery tiles, the 3D replay, upload limits, and the
    robot's numbers its quick estimate uses (a mission's ``settings.robot`` overrides them)."""
    return {
        "tile_url": settings.tile_url,
        "default_origin": {"lat": DEFAULT_ORIGIN_LAT, "lon": DEFAULT_ORIGIN_LON},
        "robot": _ROBOT,
        "replay_url": _replay_link(request, settings),
        "limits": {
            "max_body_bytes": settings.max_body_bytes,
            "max_mission_json_bytes": settings.max_mission_json_bytes,
            "max_mission_upload_bytes": settings.max_mission_upload_bytes,
            "max_log_upload_bytes": settings.max_log_upload_bytes,
            "queue_size": settings.queue_size,
            "workers": settings.workers,
            "campaign_max_runs": settings.campaign_max_runs,
            "campaigns_at_once": settings.campaigns_at_once,
        },
    }


# The RobotConfig fields the editor's quick estimate reads, under their RobotConfig names.
_ROBOT = RobotConfig().model_dump(
    include={"conservative_speed_mps", "maximum_speed_mps", "max_body_accel_mps2"}
)


def _replay_link(request: Request, settings: Settings) -> str:
    """The replay link for the UI; behind sign-in only the app's own route reaches the replay."""
    access = getattr(request.app.state, "access", None)
    if access is not None and access.enabled and not settings.replay_url:
        return "/api/runs/{run_id}/replay"
    server = getattr(request.app.state, "replay", None)
    return settings.resolved_replay_url(None if server is None else server.port)
