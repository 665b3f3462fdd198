"""Vehicle links: connect, watch, upload and download missions, command (planners only).

Viewers may read a link's status and events; the guard refuses them every POST (403), so
connecting, transfers and commands are planners' actions. Each command is logged (the service
log and the link's events) with what the vehicle answered.
"""

from __future__ import annotations

import asyncio
import dataclasses
import json
import logging
from collections.abc import AsyncIterator
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Body, Request
from fastapi.responses import StreamingResponse
from pydantic import BaseModel, ConfigDict, Field

from app.deps import StoreDep
from app.errors import ApiError, not_found
from app.links import Link, LinkRegistry
from app.store import NotFoundError
from weed_core.link import LinkError
from weed_core.mission.errors import MissionError
from weed_core.mission.model import Mission

router = APIRouter(prefix="/api/links", tags=["links"])
log = logging.getLogger("weed.links")
TRANSFER_TIMEOUT_S = 120.0  # [s] the protocol's own timeouts end a transfer well before


class LinkRequest(BaseModel):
    """A link to open."""

    model_config = ConfigDict(extra="forbid")
    endpoint: str = Field(max_length=200, description="udpin:HOST:PORT, udpout:..., tcp:...")
    mission_id: str | None = Field(
        None, max_length=100, description="the plan the session is recorded against"
    )


class UploadRequest(BaseModel):
    """What to upload."""

    model_config = ConfigDict(extra="forbid")
    mission_id: str = Field(max_length=100)
    capacity: int | None = Field(None, ge=1, le=100_000, description="items the vehicle holds")


class CommandRequest(BaseModel):
    """A command to the vehicle."""

    model_config = ConfigDict(extra="forbid")
    command: Literal["arm", "disarm", "mode", "start", "pause"]
    mode: Literal["AUTO", "HOLD"] | None = None


def _registry(request: Request) -> LinkRegistry:
    links: LinkRegistry = request.app.state.links
    return links


def _link(request: Request, link_id: str) -> Link:
    link = _registry(request).get(link_id)
    if link is None:
        raise not_found("link", link_id)
    return link


async def _wait(future: Any) -> Any:
    try:
        return await asyncio.wait_for(asyncio.wrap_future(future), TRANSFER_TIMEOUT_S)
    except LinkError as exc:
        raise ApiError(502, str(exc)) from None
    except MissionError as exc:
        raise ApiError(
            502,
            "the vehicle's mission is not a ground route we can read",
            problems=[dataclasses.asdict(p) for p in exc.problems],
        ) from None


@router.post("", status_code=201)
async def open_link(
    request: Request, store: StoreDep, body: Annotated[LinkRequest, Body()]
) -> dict[str, Any]:
    """Open a link to a MAVLink endpoint; the vehicle shows up in its status.

    With ``mission_id`` the session's run is one of that mission's runs, recorded against its
    current revision (the plan it replays and compares beside).
    """
    row = None
    if body.mission_id is not None:
        try:
            row = await asyncio.to_thread(store.get_mission, body.mission_id)
        except NotFoundError:
            raise not_found("mission", body.mission_id) from None
    try:
        link = await asyncio.to_thread(_registry(request).open, body.endpoint, row)
    except LinkError as exc:
        raise ApiError(400, str(exc)) from None
    except ValueError as exc:
        raise ApiError(409, str(exc)) from None
    return {"id": link.id, "run_id": link.run_id, **link.session.view()}


@router.get("/{link_id}")
def get_link(link_id: str, request: Request) -> dict[str, Any]:
    """Status (connecting, connected, lost), vehicle and telemetry."""
    link = _link(request, link_id)
    return {"id": link.id, "run_id": link.run_id, **link.session.view()}


@router.delete("/{link_id}")
async def close_link(link_id: str, request: Request) -> dict[str, Any]:
    """Close the link; its run log is finished and replays as a run."""
    _link(request, link_id)
    link = await asyncio.to_thread(_registry(request).close, link_id)
    if link is None:
        raise not_found("link", link_id)
    return {"id": link_id, "status": "closed", "run_id": link.run_id}


@router.post("/{link_id}/upload")
async def upload(
    link_id: str, request: Request, store: StoreDep, body: Annotated[UploadRequest, Body()]
) -> dict[str, Any]:
    """Upload a stored mission's route, fences and rally points; 502 unless all accepted."""
    link = _link(request, link_id)
    try:
        row = await asyncio.to_thread(store.get_mission, body.mission_id)
    except NotFoundError:
        raise not_found("mission", body.mission_id) from None
    mission = Mission.model_validate(row.body)
    session = link.session
    try:
        future = session.upload(mission, body.capacity)
    except LinkError as exc:
        raise ApiError(409, str(exc)) from None
    done = await _wait(future)
    log.info("link %s: mission %s uploaded", link_id, body.mission_id)
    return {"mission_id": body.mission_id, **done.as_dict()}


@router.post("/{link_id}/download", status_code=201)
async def download(link_id: str, request: Request, store: StoreDep) -> dict[str, Any]:
    """Download what the vehicle holds into a new mission; return it with the change list."""
    link = _link(request, link_id)
    try:
        future = link.session.download()
    except LinkError as exc:
        raise ApiError(409, str(exc)) from None
    got = await _wait(future)
    body = got.mission.model_dump(mode="json")
    row = await asyncio.to_thread(store.create_mission, body, "vehicle")
    link.session.add_event("download", f"downloaded into mission {row.id}")
    return {
        "mission_id": row.id,
        "changes": [c.as_dict() for c in got.notes],
        "notes": [str(c) for c in got.notes],
        "items": len(got.plan.mission),
        "fence_items": len(got.plan.fence),
        "rally_items": len(got.plan.rally),
    }


@router.post("/{link_id}/command")
async def command(
    link_id: str, request: Request, body: Annotated[CommandRequest, Body()]
) -> dict[str, Any]:
    """Send arm, disarm, mode (AUTO/HOLD), start or pause; return what the vehicle answered."""
    link = _link(request, link_id)
    if body.command == "mode" and body.mode is None:
        raise ApiError(422, "command mode needs mode: AUTO or HOLD")
    log.info(
        "link %s: command %s %s by %s",
        link_id,
        body.command,
        body.mode or "",
        request.scope.get("weed.role"),
    )
    try:
        future = link.session.command(body.command, body.mode)
    except LinkError as exc:
        raise ApiError(409, str(exc)) from None
    result = await _wait(future)
    log.info("link %s: command %s answered %s", link_id, body.command, result)
    return {
        "command": body.command,
        "mode": body.mode,
        "result": result,
        "accepted": result == "MAV_RESULT_ACCEPTED",
    }


@router.get("/{link_id}/events")
async def events(link_id: str, request: Request) -> StreamingResponse:
    """Server-sent events: ``telemetry`` snapshots (at most 20 a second) and link ``event``s."""
    link = _link(request, link_id)
    session = link.session

    async def stream() -> AsyncIterator[bytes]:
        seen = 0
        last: dict[str, Any] | None = None
        while not session.stop.is_set():
            if await request.is_disconnected():
                return
            for ev in list(session.events):
                if ev["n"] > seen:
                    seen = ev["n"]
                    yield f"event: event\ndata: {json.dumps(ev)}\n\n".encode()
            view = session.view()
            if view != last:
                last = view
                yield f"event: telemetry\ndata: {json.dumps(view)}\n\n".encode()
            await asyncio.sleep(0.05)
        yield b"event: end\ndata: {}\n\n"

    return StreamingResponse(
        stream(),
        media_type="text/event-stream",
        headers={"Cache-Control": "no-cache", "X-Accel-Buffering": "no"},
    )
