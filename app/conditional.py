"""The polled reads' answers, defined once: ETag, ``Cache-Control`` and ``304 Not Modified``.

The browser polls the mission list and the open mission. With ``Cache-Control: no-cache`` it
keeps the body and asks again with ``If-None-Match``; an unchanged answer is then a 304 with no
body (RFC 9110 section 13.1.2: weak comparison, a list of tags or ``*``). :func:`answer` makes
the status, headers and body of such a read; the routes send it through FastAPI
(:class:`AnswerResponse`) and :mod:`app.hotreads` sends the same parts from memory, so the two
ways cannot drift apart.
"""

from __future__ import annotations

import hashlib
import json
from typing import Any, NamedTuple

from starlette.responses import Response

# Stored, but asked about again before every use: a poll is never answered from a stale copy.
REVALIDATE = b"no-cache"
# The health answer changes with every run that starts or ends: never kept.
NO_STORE = b"no-store"
JSON = b"application/json"


class Answer(NamedTuple):
    """A response ready to send: status, ASGI headers, body."""

    status: int
    headers: list[tuple[bytes, bytes]]
    body: bytes


def json_bytes(payload: Any) -> bytes:
    """Compact JSON, as FastAPI's JSONResponse encodes it (the one encoding of these reads)."""
    return json.dumps(payload, ensure_ascii=False, separators=(",", ":"), allow_nan=False).encode()


def body_etag(body: bytes) -> str:
    """A strong ETag naming these exact bytes (stable across restarts, unlike a counter)."""
    return '"' + hashlib.blake2b(body, digest_size=12).hexdigest() + '"'


def matches(if_none_match: str | None, tag: str) -> bool:
    """Whether an If-None-Match header names ``tag`` (weak comparison, ``*`` matches all)."""
    if not if_none_match:
        return False
    wanted = tag.removeprefix("W/")
    for item in if_none_match.split(","):
        value = item.strip()
        if value == "*" or value.removeprefix("W/") == wanted:
            return True
    return False


def answer(body: bytes, tag: str | None, if_none_match: str | None = None) -> Answer:
    """The JSON ``body``: with its ETag and ``no-cache`` when tagged (a bodiless 304 when the
    request already holds that tag), else marked ``no-store``."""
    if tag is None:
        headers = [(b"cache-control", NO_STORE)]
    else:
        headers = [(b"etag", tag.encode()), (b"cache-control", REVALIDATE)]
        if matches(if_none_match, tag):
            return Answer(304, headers, b"")
    headers += [(b"content-length", str(len(body)).encode()), (b"content-type", JSON)]
    return Answer(200, headers, body)


class AnswerResponse(Response):
    """An :class:`Answer` sent by a route, with exactly the answer's headers."""

    def __init__(self, parts: Answer) -> None:
        super().__init__(parts.body, status_code=parts.status)
        self.raw_headers = list(parts.headers)
