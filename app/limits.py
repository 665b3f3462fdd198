"""Request body limits enforced while the body is read, and the one size policy of missions.

The size policy: a mission is stored only if its canonical JSON (compact, as stored and sent
back by GET) is at most ``Settings.max_mission_json_bytes`` (3 MiB). That leaves room for
everything a client does with it afterwards: its PUT body, even indented (up to about 2.3
times the compact size), fits ``max_body_bytes`` (8 MiB), and its export in every format (a
QGC plan, one indented item per waypoint, is the largest: up to about 4.2 times) fits the
import limit ``max_mission_upload_bytes`` (16 MiB). The settings refuse limits out of these
proportions, and ``tests/api/test_size_policy.py`` takes a mission at the limit through
every format.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from starlette.exceptions import HTTPException
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from app.errors import ApiError


def _too_large(limit: int) -> HTTPException:
    detail: Any = {"message": f"request body too large: the limit is {limit} bytes", "limit": limit}
    return HTTPException(413, detail)


def check_mission_size(size: int, limit: int) -> None:
    """Refuse (413) a mission whose stored JSON is ``size`` bytes, over ``limit``."""
    if size > limit:
        raise ApiError(
            413,
            f"the mission is too large to keep: its JSON is {size} bytes and the limit is "
            f"{limit} bytes (so that it can always be saved, exported and imported again); "
            "split it or drop routes, waypoints or items",
            limit=limit,
            size=size,
        )


class BodyLimitMiddleware:
    """Cap the request body at ``limit_for(path)`` bytes."""

    def __init__(self, app: ASGIApp, limit_for: Callable[[str], int]) -> None:
        self.app = app
        self.limit_for = limit_for

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        limit = self.limit_for(scope.get("path", ""))
        for name, value in scope.get("headers", ()):
            if name == b"content-length":
                try:
                    declared = int(value)
                except ValueError:
                    declared = -1
                if declared > limit:
                    await _send_413(send, limit)
                    return
        seen = 0

        async def limited_receive() -> Message:
            nonlocal seen
            message = await receive()
            if message["type"] == "http.request":
                seen += len(message.get("body", b""))
                if seen > limit:
                    raise _too_large(limit)
            return message

        await self.app(scope, limited_receive, send)


async def _send_413(send: Send, limit: int) -> None:
    body = (
        b'{"detail":{"message":"request body too large: the limit is '
        + str(limit).encode()
        + b' bytes","limit":'
        + str(limit).encode()
        + b"}}"
    )
    await send(
        {
            "type": "http.response.start",
            "status": 413,
            "headers": [
                (b"content-type", b"application/json"),
                (b"content-length", str(len(body)).encode()),
                (b"connection", b"close"),
            ],
        }
    )
    await send({"type": "http.response.body", "body": body})
