"""Service health and the browser's configuration."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Request

from app.deps import SettingsDep, get_jobs
from app.hotreads import health_payload
from app.settings import Settings

router = APIRouter(prefix="/api", tags=["service"])


@router.get("/health")
async def health(request: Request) -> dict[str, Any]:
    """Say the service is up, with how many runs are simulating and waiting."""
    jobs = await get_jobs(request)  # no Depends on this hot path: see app.deps
    return health_payload(jobs.running, jobs.queued)


@router.get("/config")
async def config(request: Request, settings: SettingsDep) -> dict[str, Any]:
    """What the browser needs to know: imagery tiles, the 3D replay, upload limits."""
    return {
        "tile_url": settings.tile_url,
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


def _replay_link(request: Request, settings: Settings) -> str:
    """The replay link for the UI; behind sign-in only the app's own route reaches the replay."""
    access = getattr(request.app.state, "access", None)
    if access is not None and access.enabled and not settings.replay_url:
        return "/api/runs/{run_id}/replay"
    return settings.resolved_replay_url()
