"""Mission bodies and files prepared in a worker process: scanned, validated, serialized.

FastAPI decodes and validates a body parameter on the event loop; a 10,000-obstacle mission
held ``/api/health`` for 2-3.5 s that way. The mission routes take the raw bytes instead and
send them to :class:`~app.parsepool.ParsePool`, where :func:`prepare_body` /
:func:`prepare_file` do everything heavy: the limit scans, strict validation, the size
policy, the planner checks, and the JSON text of the stored mission and of the response. The
event loop then stores the text and joins the pieces of the answer.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any, Final

from fastapi import Request
from pydantic import ValidationError

from app import missionio
from app.errors import ApiError, summarize
from app.limits import check_mission_size
from app.parsepool import ParsePool
from app.store import MissionRow, mission_counts
from weed_core.mission import Mission
from weed_core.mission.errors import MissionError
from weed_core.mission.formats._readlimits import scan_json

MISSION_REQUEST_BODY: Final = {
    "requestBody": {
        "required": True,
        "description": "a mission in the native JSON format",
        "content": {"application/json": {"schema": {"$ref": "#/components/schemas/Mission"}}},
    },
    # The routes' errors are located the way the file readers locate them (app.errors).
    "x-weed-mission-body": True,
}


@dataclass(frozen=True)
class Prepared:
    """A mission ready to store and answer with: JSON text in, JSON text out."""

    text: str
    counts: tuple[str, int, int]
    checks: str
    estimate: str
    format: str | None = None
    notes: tuple[str, ...] = ()
    changes: tuple[dict[str, str], ...] = ()

    def payload(self, row: MissionRow) -> bytes:
        """The response body :func:`app.routers.missions.payload_bytes` would make for ``row``."""
        head = _compact({"id": row.id, "revision": row.revision, "updated_at": row.updated_at})
        parts = [
            head[:-1],
            ',"mission":',
            self.text,
            ',"checks":',
            self.checks,
            ',"estimate":',
            self.estimate,
        ]
        if self.format is not None:
            parts += [',"format":', _compact(self.format), ',"notes":', _compact(list(self.notes))]
            parts += [',"changes":', _compact(list(self.changes))]
        parts.append("}")
        return "".join(parts).encode()


def _compact(value: Any) -> str:
    return json.dumps(value, separators=(",", ":"), allow_nan=False)


def _prepared(
    mission: Mission,
    max_json_bytes: int,
    fmt: str | None = None,
    notes: Any = (),
    changes: Any = (),
) -> Prepared:
    canonical = missionio.mission_json(mission)
    text = _compact(canonical)
    check_mission_size(len(text.encode()), max_json_bytes)
    return Prepared(
        text,
        mission_counts(canonical),
        _compact(missionio.checks_of(mission)),
        _compact(missionio.estimate_of(mission)),
        fmt,
        tuple(notes),
        tuple(changes),
    )


def prepare_body(raw: bytes, max_json_bytes: int) -> Prepared:
    """Scan, validate strictly, size-check and serialize a posted mission (in a worker)."""
    return _prepared(strict_mission(_scanned(raw)), max_json_bytes)


def prepare_file(
    data: bytes,
    filename: str,
    max_json_bytes: int,
    polygons: str = "obstacle",
    points: str = "route",
    into: dict[str, Any] | None = None,
) -> Prepared:
    """Read an uploaded mission file in any format, then as :func:`prepare_body` (in a worker).

    ``polygons``, ``points`` and ``into`` are the import's choices (see
    :func:`app.missionio.read_upload`).
    """
    imported = missionio.read_upload(data, filename, polygons, points, into)
    return _prepared(
        imported.mission, max_json_bytes, imported.format, imported.notes, imported.changes
    )


def validate_raw(raw: bytes) -> dict[str, Any]:
    """The validate route's answer for a body: problems, or the checks and estimate."""
    try:
        mission = strict_mission(_scanned(raw))
    except ApiError as exc:
        if exc.status != 422:
            raise
        return {"valid": False, "problems": exc.problems, "warnings": [], "estimate": None}
    checks = missionio.checks_of(mission)
    return {
        "valid": True,
        "problems": [],
        "warnings": checks["warnings"],
        "checks_available": checks["available"],
        "estimate": missionio.estimate_of(mission),
    }


def _json_type(request: Request) -> None:
    ctype = request.headers.get("content-type", "").split(";", 1)[0].strip().lower()
    if ctype and ctype != "application/json" and not ctype.endswith("+json"):
        raise ApiError(415, f"send the mission as application/json, not {ctype!r}")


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


async def read_mission(request: Request) -> Prepared:
    """The request's mission, prepared in a worker process."""
    _json_type(request)
    raw = await request.body()
    state = request.app.state
    pool: ParsePool = state.parse_pool
    return await pool.run(prepare_body, raw, state.settings.max_mission_json_bytes)


async def validate_request(request: Request) -> dict[str, Any]:
    """The validate route's answer, made in a worker process."""
    _json_type(request)
    raw = await request.body()
    pool: ParsePool = request.app.state.parse_pool
    return await pool.run(validate_raw, raw)
