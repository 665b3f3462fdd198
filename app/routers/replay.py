"""3D replay of runs: the link that opens a run in the viser replay, and downloadable replays.

The replay server starts and stops with the app (this router's lifespan, merged into the
app's by ``include_router``); it listens on ``settings.replay_port`` at the app's host.
"""

from __future__ import annotations

import logging
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from pathlib import Path
from typing import Annotated, Any

from fastapi import APIRouter, FastAPI, Query, Request
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import RedirectResponse, Response

from app.deps import SettingsDep, StoreDep
from app.errors import ApiError, not_found
from app.parsepool import ParsePool
from app.replay.export import record_replay, replay_html
from app.replay.gate import ReplayGate
from app.replay.pictures import load_pictures
from app.replay.server import ReplayServer
from app.replay.service import load_run_file, replay_url, start_replay_server
from app.routers.replay_proxy import is_proxied, proxied_replay_url
from app.routers.runs import log_path
from app.settings import Settings
from app.store import NotFoundError, Store
from weed_core.outcome import outcome_text

log = logging.getLogger("weed.app")


@asynccontextmanager
async def lifespan(app: FastAPI) -> AsyncIterator[None]:
    """Start the replay server with the app and stop it with the app."""
    settings: Settings = app.state.settings
    server: ReplayServer | None = None
    try:
        # Behind access control, viser listens on loopback only and is reached through the
        # app (app.routers.replay_proxy), where the sign-in applies.
        access = getattr(app.state, "access", None)
        enabled = access is not None and access.enabled
        if enabled:
            settings = settings.model_copy(update={"host": "127.0.0.1"})
        server = start_replay_server(settings, gate=_gate(settings, access, enabled))
        log.info("3D replay on %s", server.url_for())
    except OSError as exc:  # the app still serves; the replay routes answer 503
        log.error("3D replay not started on port %s: %s", settings.replay_port, exc)
    app.state.replay = server
    try:
        yield
    finally:
        if server is not None:
            server.stop()


def _gate(settings: Settings, access: Any, enabled: bool) -> ReplayGate:
    """Who may open the replay port's websockets: the relay alone behind access control."""
    hosts = set(access.allowed_hosts) if access is not None else set()
    origins = {f"http://{h if ':' not in h else f'[{h}]'}:{settings.port}" for h in hosts}
    if access is not None and access.public_origin:
        origins.add(access.public_origin)
    return ReplayGate.for_app(enabled, hosts, origins)


router = APIRouter(prefix="/api", tags=["replay"], lifespan=lifespan)


def _log_file(store: Store, settings: Settings, run_id: str) -> Path:
    try:
        store.get_run(run_id)
    except NotFoundError:
        raise not_found("run", run_id) from None
    path = Path(log_path(settings, run_id))
    if not path.is_file():
        raise ApiError(409, f"run {run_id!r} has no log yet (still queued, running or failed)")
    return path


def _public_base(settings: Settings) -> str | None:
    """The replay's public address from ``replay_url``, when it is one (``http://host:port``).

    A template such as ``/api/runs/{run_id}/replay`` (this route, for the UI's link) is not
    an address of the replay server, so it must not be used as one.
    """
    base = settings.replay_url
    if base.startswith(("http://", "https://")) and "{run_id}" not in base:
        return base
    return None


@router.get("/runs/{run_id}/replay", response_model=None)
async def open_replay(
    run_id: str,
    request: Request,
    store: StoreDep,
    settings: SettingsDep,
    t: Annotated[float | None, Query(ge=0.0, le=1e7, description="opening time, s")] = None,
) -> dict[str, Any] | RedirectResponse:
    """Load the run into the 3D replay and return ``{"url": ...}`` that opens it (at time t).

    A browser following a link here (it asks for HTML, not JSON) is redirected to the replay.
    """
    path = _log_file(store, settings, run_id)
    server: ReplayServer | None = getattr(request.app.state, "replay", None)
    if server is None:
        raise ApiError(503, "the 3D replay server is not running")
    try:
        # The link comes from configuration (the bound address, WEED_REPLAY_URL or
        # WEED_PUBLIC_URL), never from the request's Host.
        url = await run_in_threadpool(
            replay_url, server, run_id, path, None, _public_base(settings), t
        )
    except ValueError as exc:
        raise ApiError(422, str(exc), problems=[{"file": path.name, "message": str(exc)}]) from None
    if is_proxied(request):
        url = proxied_replay_url(settings, run_id)
    accept = request.headers.get("accept", "")
    if "text/html" in accept and "application/json" not in accept:
        return RedirectResponse(url, status_code=307)
    return {"url": url, "run_id": run_id}


def recording_of(path: Path, run_id: str, as_html: bool = False, title: str | None = None) -> bytes:
    """Read a run's log and its pictures (the kept thumbnails); record its replay (or page)."""
    data = load_run_file(path)
    body = record_replay(data, run_id, pictures=load_pictures(path, data))
    page_title = title or f"weed replay {run_id}"
    return replay_html(body, title=page_title).encode() if as_html else body


async def _recording(
    request: Request,
    store: Store,
    settings: Settings,
    run_id: str,
    as_html: bool = False,
    title: str | None = None,
) -> bytes:
    path = _log_file(store, settings, run_id)
    # In a parse worker process: reading the log and serializing the scene hold the GIL for
    # 0.1-0.5 s a download, which /api/health would wait for (viewers may ask for it too).
    pool: ParsePool = request.app.state.parse_pool
    try:
        return await pool.run(recording_of, path, run_id, as_html, title)
    except ValueError as exc:
        raise ApiError(422, str(exc), problems=[{"file": path.name, "message": str(exc)}]) from None


@router.get("/runs/{run_id}/replay.viser")
async def download_viser(
    run_id: str, request: Request, store: StoreDep, settings: SettingsDep
) -> Response:
    """Download the replay as a ``.viser`` recording (plays in viser's client, no server)."""
    body = await _recording(request, store, settings, run_id)
    return Response(
        body,
        media_type="application/octet-stream",
        headers={"Content-Disposition": f'attachment; filename="{run_id}.viser"'},
    )


@router.get("/runs/{run_id}/replay.html")
async def download_html(
    run_id: str, request: Request, store: StoreDep, settings: SettingsDep
) -> Response:
    """Download the replay as one self-contained HTML page (open it from disk)."""
    try:
        outcome = store.get_run(run_id)["outcome"]
    except NotFoundError:
        raise not_found("run", run_id) from None
    suffix = "" if outcome is None else f" · {outcome_text(outcome)}"
    title = f"weed replay {run_id}{suffix}"
    body = await _recording(request, store, settings, run_id, as_html=True, title=title)
    return Response(
        body,
        media_type="text/html",
        headers={"Content-Disposition": f'attachment; filename="{run_id}-replay.html"'},
    )
