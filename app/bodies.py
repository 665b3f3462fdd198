"""Mission bodies read off the event loop: scan, parse, validate and size-check in a bounded pool.

FastAPI decodes and validates a body parameter on the event loop; a 10,000-obstacle mission
held ``/api/health`` for 2-3.5 s that way. The mission routes take the raw bytes instead and
hand them to :class:`ParsePool`: a few threads (the parsers hold the GIL only between
switch intervals, so the loop keeps answering) behind a bounded wait, beyond which the
service answers 503 with ``Retry-After`` instead of queueing without end.
"""

from __future__ import annotations

import asyncio
import json
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any, Final, TypeVar

from fastapi import Request
from pydantic import ValidationError

from app import missionio
from app.errors import ApiError, summarize
from app.limits import check_mission_size
from weed_core.mission import Mission
from weed_core.mission.errors import MissionError
from weed_core.mission.formats._readlimits import scan_json

T = TypeVar("T")

MISSION_REQUEST_BODY: Final = {
    "requestBody": {
        "required": True,
        "description": "a mission in the native JSON format",
        "content": {"application/json": {"schema": {"$ref": "#/components/schemas/Mission"}}},
    },
    # The routes' errors are located the way the file readers locate them (app.errors).
    "x-weed-mission-body": True,
}


class ParsePool:
    """A few threads for heavy parsing, with at most ``waiting`` requests queued for them."""

    def __init__(self, workers: int = 2, waiting: int = 16) -> None:
        self._pool = ThreadPoolExecutor(workers, thread_name_prefix="weed-parse")
        self._capacity = workers + waiting
        self._busy = 0

    async def run(self, fn: Callable[..., T], *args: Any) -> T:
        """Run ``fn(*args)`` in the pool; 503 when too many requests already wait for it."""
        if self._busy >= self._capacity:
            raise ApiError(
                503,
                f"the server is parsing {self._busy} uploads; try again in a few seconds",
                headers={"Retry-After": "2"},
            )
        self._busy += 1  # the event loop is the only writer: no lock needed
        try:
            return await asyncio.get_running_loop().run_in_executor(self._pool, fn, *args)
        finally:
            self._busy -= 1

    def close(self) -> None:
        """Stop the threads once the work in hand is done."""
        self._pool.shutdown(wait=False, cancel_futures=True)


@dataclass(frozen=True)
class MissionBody:
    """A posted mission: the validated model and its canonical JSON."""

    mission: Mission
    data: dict[str, Any]


def _json_type(request: Request) -> None:
    ctype = request.headers.get("content-type", "").split(";", 1)[0].strip().lower()
    if ctype and ctype != "application/json" and not ctype.endswith("+json"):
        raise ApiError(415, f"send the mission as application/json, not {ctype!r}")


def parse_mission(raw: bytes, max_json_bytes: int) -> MissionBody:
    """Scan, decode, validate and size-check a mission body (runs in the pool)."""
    mission = strict_mission(_scanned(raw))
    canonical = missionio.mission_json(mission)
    check_mission_size(canonical, max_json_bytes)
    return MissionBody(mission, canonical)


def _scanned(raw: bytes) -> bytes:
    if not raw.strip():
        raise ApiError(400, "the request has no body: send a mission as JSON")
    try:
        scan_json(raw, "body")
    except MissionError as exc:
        raise ApiError(413, f"request body refused: {exc.problems[0].message}") from None
    return raw


def strict_mission(raw: bytes) -> Mission:
    """Validate JSON bytes as a mission, strictly: ``false`` or ``"1.5"`` is not a number.

    Pydantic's lax mode took booleans and numeric strings as numbers. Strict validation of
    the JSON itself is also the fast path (no Python objects first). Only when it fails is
    the body decoded in Python, to name the items the problems are in.
    """
    try:
        return Mission.model_validate_json(raw, strict=True)
    except ValidationError as exc:
        data = _decode(raw)
        if any(e["type"] == "json_invalid" for e in exc.errors()):
            # NaN or Infinity, which Python's decoder takes: the model names the field.
            return missionio.validate_body(data)
        problems = missionio.validation_problems(exc, data)
        raise ApiError(422, summarize(problems, "mission"), problems=problems) from None


def _decode(raw: bytes) -> Any:
    try:
        return json.loads(raw)
    except json.JSONDecodeError as exc:
        where = f" at line {exc.lineno} col {exc.colno}"
        problem = {"file": "body", "item": "body", "field": "", "message": exc.msg + where}
        raise ApiError(400, f"malformed JSON{where}: {exc.msg}", problems=[problem]) from None
    except (ValueError, RecursionError) as exc:
        message = str(exc) if isinstance(exc, ValueError) else "nested too deeply"
        problem = {"file": "body", "item": "body", "field": "", "message": message}
        raise ApiError(400, f"malformed JSON: {message}", problems=[problem]) from None


async def read_mission(request: Request) -> MissionBody:
    """The request's mission, parsed and validated off the event loop."""
    _json_type(request)
    raw = await request.body()
    state = request.app.state
    pool: ParsePool = state.parse_pool
    return await pool.run(parse_mission, raw, state.settings.max_mission_json_bytes)


async def read_json(request: Request) -> bytes:
    """A JSON body's bytes (the validate route), scanned off the event loop."""
    _json_type(request)
    raw = await request.body()
    pool: ParsePool = request.app.state.parse_pool
    return await pool.run(_scanned, raw)
