"""The three reads every open browser tab polls, answered from memory ahead of the app.

``GET /api/health``, ``GET /api/missions`` and ``GET /api/missions/{id}`` cost 90-140 us of
CPU each through FastAPI's middleware, routing, request and response objects even when the
body is a cached byte string (bench/bench_api.py); uvicorn's own work per request is about
30 us. :class:`HotReads` sits in front of the whole middleware stack (see
``app.main.WeedApp``) and sends the cached bytes itself, in a few microseconds, when the
cache has an entry for the store's current write generation (:mod:`app.cache`), with the
status, headers and body the routes send: both make them with :func:`app.conditional.answer`
(ETag, ``Cache-Control``, ``304 Not Modified`` for ``If-None-Match``). Everything else, a cache
miss or a request with a body included, goes on to the app, whose routes fill the cache (and
define the OpenAPI schema).
"""

from __future__ import annotations

from typing import Any

from starlette.datastructures import State
from starlette.types import ASGIApp, Receive, Scope, Send

from app.conditional import Answer, answer, json_bytes
from weed_core import __version__, _native

MISSIONS = "/api/missions"
MISSION_PREFIX = "/api/missions/"
HEALTH = "/api/health"


def health_payload(running: int, queued: int) -> dict[str, Any]:
    """What ``GET /api/health`` says."""
    return {
        "status": "ok",
        "version": __version__,
        # "compiled", or why the simulator's plain-Python sources run (weed_core._native)
        "simulator_build": _native.mode(),
        "runs_running": running,
        "queue": queued,
    }


def health_answer(running: int, queued: int) -> Answer:
    """The answer to ``GET /api/health`` (the route and the memory answer both send this)."""
    return answer(json_bytes(health_payload(running, queued)), None)


def _request_headers(scope: Scope) -> tuple[bool, str | None]:
    """Whether the request says a body follows (the app's body limit then has its say), and
    its If-None-Match."""
    has_body, if_none_match = False, None
    for name, value in scope["headers"]:
        if (name == b"content-length" and value != b"0") or name == b"transfer-encoding":
            has_body = True
        elif name == b"if-none-match":
            if_none_match = value.decode("latin-1")
    return has_body, if_none_match


class HotReads:
    """Answer the hot GETs from the response cache; pass everything else on."""

    def __init__(self, app: ASGIApp, state: State) -> None:
        self.app = app
        self.state = state
        self._health: dict[tuple[int, int], Answer] = {}

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] == "http" and scope["method"] == "GET" and not scope.get("root_path"):
            try:
                has_body, if_none_match = _request_headers(scope)
                parts = None if has_body else self._answer(scope["path"], if_none_match)
            except Exception:  # outside the error handlers: let the app answer (and log) it
                parts = None
            if parts is not None:
                start = {"type": "http.response.start", "status": parts.status}
                await send({**start, "headers": parts.headers})
                await send({"type": "http.response.body", "body": parts.body})
                return
        await self.app(scope, receive, send)

    def _answer(self, path: str, if_none_match: str | None) -> Answer | None:
        """The answer for ``path`` if its body is in memory, else None."""
        state = self.state
        if path == HEALTH:
            jobs = getattr(state, "jobs", None)
            if jobs is None:  # the service has not started: the app answers
                return None
            key = (jobs.running, jobs.queued)
            parts = self._health.get(key)
            if parts is None:
                if len(self._health) > 64:
                    self._health.clear()
                parts = self._health[key] = health_answer(*key)
            return parts
        if not path.startswith(MISSIONS):
            return None
        store = getattr(state, "store", None)
        if store is None:
            return None
        if path == MISSIONS:
            listed = state.cache.get_list(store.generation)
            return None if listed is None else answer(listed.body, listed.etag, if_none_match)
        ident = path[len(MISSION_PREFIX) :]
        if not path.startswith(MISSION_PREFIX) or not ident or "/" in ident:
            return None
        current = state.cache.get_current(ident, store.generation)
        return None if current is None else answer(current.body, current.etag, if_none_match)
