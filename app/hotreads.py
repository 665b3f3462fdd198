"""The three reads every open browser tab polls, answered from memory ahead of the app.

``GET /api/health``, ``GET /api/missions`` and ``GET /api/missions/{id}`` cost 90-140 us of
CPU each through FastAPI's middleware, routing, request and response objects even when the
body is a cached byte string (bench/bench_api.py); uvicorn's own work per request is about
30 us. :class:`HotReads` sits in front of the whole middleware stack (see
``app.main.WeedApp``) and sends the cached bytes itself, in a few microseconds, when the
cache has an entry for the store's current write generation (:mod:`app.cache`), with the
status, headers and body the routes send. Everything else, a cache miss or a request with a
body included, goes on to the app, whose routes fill the cache: they stay the one definition
of these responses (and of the OpenAPI schema).
"""

from __future__ import annotations

import json
from typing import Any

from starlette.datastructures import State
from starlette.types import ASGIApp, Receive, Scope, Send

from app.cache import json_headers
from weed_core import __version__, _native

MISSIONS = "/api/missions"
MISSION_PREFIX = "/api/missions/"
HEALTH = "/api/health"


def health_payload(running: int, queued: int) -> dict[str, Any]:
    """What ``GET /api/health`` says (the route and the cached answer both use this)."""
    return {
        "status": "ok",
        "version": __version__,
        # "compiled", or why the simulator's plain-Python sources run (weed_core._native)
        "simulator_build": _native.mode(),
        "runs_running": running,
        "queue": queued,
    }


def health_body(running: int, queued: int) -> bytes:
    """The body of ``GET /api/health``, as FastAPI's JSONResponse would encode it."""
    payload = health_payload(running, queued)
    return json.dumps(payload, ensure_ascii=False, separators=(",", ":")).encode()


def _has_body(scope: Scope) -> bool:
    """Whether the request says a body follows (the app's body limit then has its say)."""
    for name, value in scope["headers"]:
        if (name == b"content-length" and value != b"0") or name == b"transfer-encoding":
            return True
    return False


class HotReads:
    """Answer the hot GETs from the response cache; pass everything else on."""

    def __init__(self, app: ASGIApp, state: State) -> None:
        self.app = app
        self.state = state
        self._health: dict[tuple[int, int], tuple[bytes, list[tuple[bytes, bytes]]]] = {}

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] == "http" and scope["method"] == "GET" and not scope.get("root_path"):
            try:
                answer = None if _has_body(scope) else self._answer(scope["path"])
            except Exception:  # outside the error handlers: let the app answer (and log) it
                answer = None
            if answer is not None:
                body, headers = answer
                await send({"type": "http.response.start", "status": 200, "headers": headers})
                await send({"type": "http.response.body", "body": body})
                return
        await self.app(scope, receive, send)

    def _answer(self, path: str) -> tuple[bytes, list[tuple[bytes, bytes]]] | None:
        """The body and headers for ``path`` if they are in memory, else None."""
        state = self.state
        if path == HEALTH:
            jobs = getattr(state, "jobs", None)
            if jobs is None:  # the service has not started: the app answers
                return None
            key = (jobs.running, jobs.queued)
            answer = self._health.get(key)
            if answer is None:
                if len(self._health) > 64:
                    self._health.clear()
                body = health_body(*key)
                answer = self._health[key] = (body, json_headers(body))
            return answer
        if not path.startswith(MISSIONS):
            return None
        store = getattr(state, "store", None)
        if store is None:
            return None
        if path == MISSIONS:
            return state.cache.get_list_headers(store.generation)  # type: ignore[no-any-return]
        ident = path[len(MISSION_PREFIX) :]
        if not path.startswith(MISSION_PREFIX) or not ident or "/" in ident:
            return None
        current = state.cache.get_current(ident, store.generation)
        return None if current is None else (current.body, current.headers)
