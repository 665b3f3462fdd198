"""Runs: start a simulation, follow it, cancel it, fetch its log; history per mission."""

from __future__ import annotations

import json
import secrets
from collections.abc import AsyncIterator
from typing import Annotated, Any

from fastapi import APIRouter, Body, Request
from fastapi.responses import FileResponse, StreamingResponse
from pydantic import BaseModel, ConfigDict, Field

from app.deps import JobsDep, SettingsDep, StoreDep
from app.errors import ApiError, not_found
from app.jobs import QueueFullError
from app.settings import Settings
from app.store import NotFoundError, Store

router = APIRouter(prefix="/api", tags=["runs"])


class RunRequest(BaseModel):
    """What a new run may specify."""

    model_config = ConfigDict(extra="forbid")

    seed: int | None = Field(None, ge=0, le=2**63 - 1, description="random seed; None: random")


def log_path(settings: Settings, run_id: str) -> Any:
    """Where a run's MCAP log lives (run ids are generated here, never taken from a client)."""
    return settings.runs_dir / f"{run_id}.mcap"


def _run(store: Store, run_id: str) -> dict[str, Any]:
    try:
        return store.get_run(run_id)
    except NotFoundError:
        raise not_found("run", run_id) from None


@router.post("/missions/{mission_id}/runs", status_code=202)
async def start_run(
    mission_id: str,
    store: StoreDep,
    jobs: JobsDep,
    settings: SettingsDep,
    request: Annotated[RunRequest | None, Body()] = None,
) -> dict[str, Any]:
    """Queue a simulation of the mission's current revision; 503 when the queue is full."""
    try:
        row = store.get_mission(mission_id)
    except NotFoundError:
        raise not_found("mission", mission_id) from None
    seed = request.seed if request is not None and request.seed is not None else None
    if seed is None:
        seed = secrets.randbelow(2**31)
    if jobs.queued + jobs.running >= jobs.queue_size:
        raise _queue_full(jobs.queue_size)
    run = store.create_run(mission_id, row.revision, seed, name=row.name)
    spec = {"mission": row.body, "seed": seed, "log_path": str(log_path(settings, run["id"]))}
    try:
        jobs.submit(run["id"], spec)
    except QueueFullError:
        store.delete_run(run["id"])
        raise _queue_full(jobs.queue_size) from None
    return {"id": run["id"], "status": "queued", "mission_id": mission_id, "seed": seed}


def _queue_full(size: int) -> ApiError:
    return ApiError(
        503,
        f"the run queue is full ({size} runs queued or running); try again when one finishes",
        headers={"Retry-After": "5"},
    )


@router.get("/missions/{mission_id}/runs")
def list_runs(mission_id: str, store: StoreDep) -> list[dict[str, Any]]:
    """The mission's runs, newest first."""
    try:
        store.current_revision(mission_id)
    except NotFoundError:
        raise not_found("mission", mission_id) from None
    return store.list_runs(mission_id)


@router.get("/runs/{run_id}")
def get_run(run_id: str, store: StoreDep, jobs: JobsDep) -> dict[str, Any]:
    """Status, progress, summary of one run."""
    run = _run(store, run_id)
    live = jobs.snapshot(run_id)
    if live is not None and run["status"] in ("queued", "running"):
        run.update(live)
    return run


@router.post("/runs/{run_id}/cancel")
def cancel_run(run_id: str, store: StoreDep, jobs: JobsDep) -> dict[str, Any]:
    """Ask a queued or running run to stop; a finished run is left as it is (409)."""
    run = _run(store, run_id)
    if not jobs.cancel(run_id):
        raise ApiError(409, f"run {run_id!r} is {run['status']}, not queued or running")
    return {"id": run_id, "status": "cancelling"}


@router.get("/runs/{run_id}/stream")
async def stream_run(run_id: str, store: StoreDep, jobs: JobsDep, request: Request) -> Any:
    """Server-sent events of {status, progress, sim_time_s} until the run ends."""
    run = _run(store, run_id)

    async def events() -> AsyncIterator[bytes]:
        last: dict[str, Any] = {}
        async for snap in jobs.watch(run_id):
            if await request.is_disconnected():
                return
            if not snap:
                yield b": keep-alive\n\n"
                continue
            last = snap
            yield f"event: progress\ndata: {json.dumps(snap)}\n\n".encode()
        # The run has ended (or was not active): the store has its final state.
        final = store.get_run(run_id)
        snap = {k: final[k] for k in ("status", "progress", "sim_time_s")}
        if snap != last:
            yield f"event: progress\ndata: {json.dumps(snap)}\n\n".encode()
        yield f"event: end\ndata: {json.dumps(snap)}\n\n".encode()

    del run
    return StreamingResponse(
        events(),
        media_type="text/event-stream",
        headers={"Cache-Control": "no-cache", "X-Accel-Buffering": "no"},
    )


@router.get("/runs/{run_id}/log.mcap")
def download_log(run_id: str, store: StoreDep, settings: SettingsDep) -> FileResponse:
    """The run's MCAP log."""
    run = _run(store, run_id)
    path = log_path(settings, run_id)
    if not path.is_file():
        raise ApiError(404, f"run {run_id!r} ({run['status']}) has no log")
    return FileResponse(
        path,
        media_type="application/octet-stream",
        filename=f"weed-run-{run_id}.mcap",
    )
