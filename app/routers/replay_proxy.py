"""The 3D replay through the app's own port, behind the same sign-in as everything else.

With access control on, the viser server binds 127.0.0.1 only and browsers reach it here:
``GET /replay/run/<id>/`` is viser's client page (one self-contained HTML file from the viser
package), and that page opens its websocket on its own address without the trailing slash,
``/replay/run/<id>``, which this module relays to viser's ``/run/<id>``. The page and the
websocket are same-origin requests to the app, so the session cookie goes with them and
:mod:`app.guard` checks both (the websocket's ``Origin`` too). A signed short-lived link to
viser's own port was the other choice; it would leave that port published and viser's HTTP
side unauthenticated, and needs a second port through every proxy and firewall.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import urllib.parse
from pathlib import Path

import viser
import websockets
from fastapi import APIRouter, Request, WebSocket
from fastapi.responses import FileResponse
from starlette.websockets import WebSocketDisconnect
from websockets.asyncio.client import connect
from websockets.typing import Subprotocol

from app.errors import ApiError
from app.replay.gate import KEY_HEADER
from app.replay.server import RUN_PATH_PREFIX, ReplayServer
from app.settings import Settings

log = logging.getLogger("weed.app")

PREFIX = "/replay"
CLIENT_PAGE = Path(viser.__file__).resolve().parent / "client" / "build" / "index.html"

router = APIRouter(tags=["replay"])


def proxied_replay_url(settings: Settings, run_id: str) -> str:
    """The link that opens a run in the proxied replay: ``WEED_PUBLIC_URL`` + path, or the path.

    Built from configuration only: a path resolves against the address the browser used for
    the app, which is the one that works through port mappings and reverse proxies.
    """
    base = settings.public_url.rstrip("/")
    return f"{base}{PREFIX}{RUN_PATH_PREFIX}{urllib.parse.quote(run_id, safe='')}/"


def _page() -> FileResponse:
    if not CLIENT_PAGE.is_file():
        raise ApiError(503, "the installed viser has no client page to serve")
    return FileResponse(CLIENT_PAGE, media_type="text/html", headers={"Cache-Control": "no-cache"})


@router.get(PREFIX + "/", include_in_schema=False)
async def replay_page() -> FileResponse:
    """viser's client page for the most recently opened run."""
    return _page()


@router.get(PREFIX + RUN_PATH_PREFIX + "{run_id}/", include_in_schema=False)
async def replay_run_page(run_id: str) -> FileResponse:
    """viser's client page; its websocket (this path without the slash) selects the run."""
    return _page()


@router.websocket(PREFIX)
async def relay_latest(websocket: WebSocket) -> None:
    """Relay a replay tab that names no run to the viser server."""
    await _relay(websocket, "/")


@router.websocket(PREFIX + RUN_PATH_PREFIX + "{run_id}")
async def relay_run(websocket: WebSocket, run_id: str) -> None:
    """Relay a replay tab's websocket to viser's ``/run/<id>``."""
    await _relay(websocket, RUN_PATH_PREFIX + urllib.parse.quote(run_id, safe=""))


async def _relay(websocket: WebSocket, path: str) -> None:
    server: ReplayServer | None = getattr(websocket.app.state, "replay", None)
    if server is None:
        await websocket.close(code=1011, reason="the 3D replay server is not running")
        return
    offered = [Subprotocol(p) for p in websocket.scope.get("subprotocols", [])]
    try:
        # Messages from viser (meshes, images) can be large; the browser's side is bounded
        # by uvicorn's ws_max_size.
        backend = await connect(
            f"ws://127.0.0.1:{server.port}{path}",
            subprotocols=offered or None,
            max_size=None,
            compression=None,
            open_timeout=10,
            # The key that tells viser's port this is the relay, behind the sign-in.
            additional_headers={KEY_HEADER: server.gate.key},
        )
    except (OSError, websockets.exceptions.WebSocketException, TimeoutError) as exc:
        log.warning("replay relay could not reach viser: %s", exc)
        await websocket.close(code=1011, reason="the 3D replay server did not answer")
        return
    await websocket.accept(subprotocol=backend.subprotocol)

    async def to_browser() -> None:
        async for message in backend:
            if isinstance(message, bytes):
                await websocket.send_bytes(message)
            else:
                await websocket.send_text(message)

    async def to_viser() -> None:
        while True:
            event = await websocket.receive()
            if event["type"] == "websocket.disconnect":
                return
            if event.get("bytes") is not None:
                await backend.send(event["bytes"])
            elif event.get("text") is not None:
                await backend.send(event["text"])

    tasks = [asyncio.create_task(to_browser()), asyncio.create_task(to_viser())]
    try:
        await asyncio.wait(tasks, return_when=asyncio.FIRST_COMPLETED)
    finally:
        for task in tasks:
            task.cancel()
        await asyncio.gather(*tasks, return_exceptions=True)
        await backend.close()
        with contextlib.suppress(RuntimeError, WebSocketDisconnect):  # the tab went already
            await websocket.close()


def is_proxied(request: Request) -> bool:
    """Whether this service hands out proxied replay links (access control is on)."""
    return bool(getattr(request.app.state, "access", None) and request.app.state.access.enabled)
