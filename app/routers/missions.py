"""Missions: CRUD with every revision kept, optimistic concurrency, import, export, checks."""

from __future__ import annotations

import json
import re
from typing import Annotated, Any

from fastapi import APIRouter, Body, Header, Query, Response, UploadFile
from pydantic import ValidationError

from app import missionio
from app.deps import StoreDep
from app.errors import ApiError, not_found, problems_from_errors
from app.store import MissionRow, NotFoundError, StaleRevisionError, Store
from weed_core.mission import Mission

router = APIRouter(prefix="/api/missions", tags=["missions"])

IfMatch = Annotated[
    str | None, Header(description='the ETag of the revision being replaced: "<id>-<revision>"')
]


def etag(ident: str, revision: int) -> str:
    """The ETag of one revision of a mission."""
    return f'"{ident}-{revision}"'


def _expected_revision(ident: str, if_match: str, store: Store) -> int:
    """The revision an If-Match header names (``*`` is the current one); 412 if not this one."""
    value = if_match.strip()
    if value == "*":
        return _current(store, ident)
    value = value.removeprefix("W/").strip('"')
    tag_id, _, rev = value.rpartition("-")
    if tag_id != ident or not rev.isdigit():
        current = _current(store, ident)
        raise ApiError(
            412,
            f"If-Match {if_match!r} does not name a revision of mission {ident!r}",
            current_revision=current,
            headers={"ETag": etag(ident, current)},
        )
    return int(rev)


def _current(store: Store, ident: str) -> int:
    try:
        return store.current_revision(ident)
    except NotFoundError:
        raise not_found("mission", ident) from None


def _stale(ident: str, exc: StaleRevisionError, expected: int) -> ApiError:
    return ApiError(
        412,
        f"mission {ident!r} was saved by someone else: you edited revision {expected}, "
        f"the current revision is {exc.current}; reload it and apply your change again",
        current_revision=exc.current,
        headers={"ETag": etag(ident, exc.current)},
    )


def _require_if_match(if_match: str | None) -> str:
    if not if_match:
        raise ApiError(428, "If-Match is required: send the ETag of the revision you edited")
    return if_match


def mission_payload(row: MissionRow, mission: Mission | None = None) -> dict[str, Any]:
    """The body of a mission response: the mission with its checks and estimate."""
    model = mission if mission is not None else Mission.model_validate(row.body)
    return {
        "id": row.id,
        "revision": row.revision,
        "updated_at": row.updated_at,
        "mission": row.body,
        "checks": missionio.checks_of(model),
        "estimate": missionio.estimate_of(model),
    }


def _get_row(store: Store, ident: str) -> MissionRow:
    try:
        return store.get_mission(ident)
    except NotFoundError:
        raise not_found("mission", ident) from None


def _safe_filename(name: str) -> str:
    stem = re.sub(r"[^A-Za-z0-9._-]+", "-", name).strip("-.") or "mission"
    return stem[:80]


@router.get("")
def list_missions(store: StoreDep) -> list[dict[str, Any]]:
    """Every mission: id, name, revision, updated_at, route and waypoint counts."""
    return store.list_missions()


@router.post("", status_code=201)
def create_mission(mission: Mission, store: StoreDep, response: Response) -> dict[str, Any]:
    """Store a new mission (native JSON) as revision 1."""
    row = store.create_mission(missionio.mission_json(mission))
    response.headers["ETag"] = etag(row.id, row.revision)
    return mission_payload(row, mission)


@router.post("/validate")
def validate_mission(body: Annotated[Any, Body()]) -> dict[str, Any]:
    """Validate and check a mission without saving it (the editor's live checks)."""
    try:
        mission = Mission.model_validate(body)
    except ValidationError as exc:
        problems = problems_from_errors(exc.errors())
        return {"valid": False, "problems": problems, "warnings": [], "estimate": None}
    checks = missionio.checks_of(mission)
    return {
        "valid": True,
        "problems": [],
        "warnings": checks["warnings"],
        "checks_available": checks["available"],
        "estimate": missionio.estimate_of(mission),
    }


@router.post("/import", status_code=201)
async def import_mission(file: UploadFile, store: StoreDep, response: Response) -> dict[str, Any]:
    """Create a mission from an uploaded file in any supported format."""
    filename = file.filename or "upload"
    data = await file.read()
    if not data:
        raise ApiError(
            400,
            f"{filename} is empty",
            problems=[{"file": filename, "item": "", "field": "", "message": "empty file"}],
        )
    mission = missionio.read_upload(data, filename)
    row = store.create_mission(missionio.mission_json(mission), source=filename)
    response.headers["ETag"] = etag(row.id, row.revision)
    return mission_payload(row, mission)


@router.get("/{mission_id}")
def get_mission(mission_id: str, store: StoreDep, response: Response) -> dict[str, Any]:
    """The current revision with its checks and estimate."""
    row = _get_row(store, mission_id)
    response.headers["ETag"] = etag(row.id, row.revision)
    return mission_payload(row)


@router.put("/{mission_id}")
def save_mission(
    mission_id: str,
    mission: Mission,
    store: StoreDep,
    response: Response,
    if_match: IfMatch = None,
) -> dict[str, Any]:
    """Save a new revision; 412 if the If-Match revision is not the current one."""
    expected = _expected_revision(mission_id, _require_if_match(if_match), store)
    try:
        row = store.save_mission(mission_id, expected, missionio.mission_json(mission))
    except NotFoundError:
        raise not_found("mission", mission_id) from None
    except StaleRevisionError as exc:
        raise _stale(mission_id, exc, expected) from None
    response.headers["ETag"] = etag(row.id, row.revision)
    return mission_payload(row, mission)


@router.delete("/{mission_id}")
def delete_mission(mission_id: str, store: StoreDep, if_match: IfMatch = None) -> dict[str, Any]:
    """Delete a mission with its revisions and runs (If-Match optional)."""
    expected = _expected_revision(mission_id, if_match, store) if if_match else None
    try:
        runs = store.delete_mission(mission_id, expected)
    except NotFoundError:
        raise not_found("mission", mission_id) from None
    except StaleRevisionError as exc:
        raise _stale(mission_id, exc, expected or 0) from None
    return {"id": mission_id, "deleted": True, "runs_deleted": runs}


@router.get("/{mission_id}/revisions")
def list_revisions(mission_id: str, store: StoreDep) -> list[dict[str, Any]]:
    """Every saved revision: revision, saved_at, name (newest first)."""
    try:
        return store.list_revisions(mission_id)
    except NotFoundError:
        raise not_found("mission", mission_id) from None


@router.get("/{mission_id}/revisions/{revision}")
def get_revision(mission_id: str, revision: int, store: StoreDep) -> dict[str, Any]:
    """The mission JSON of one revision."""
    _current(store, mission_id)
    try:
        return store.get_revision(mission_id, revision)
    except NotFoundError:
        raise ApiError(404, f"mission {mission_id!r} has no revision {revision}") from None


@router.post("/{mission_id}/revisions/{revision}/restore")
def restore_revision(
    mission_id: str,
    revision: int,
    store: StoreDep,
    response: Response,
    if_match: IfMatch = None,
) -> dict[str, Any]:
    """Save an old revision again as the newest one."""
    expected = _expected_revision(mission_id, _require_if_match(if_match), store)
    try:
        body = store.get_revision(mission_id, revision)
    except NotFoundError:
        raise ApiError(404, f"mission {mission_id!r} has no revision {revision}") from None
    try:
        row = store.save_mission(mission_id, expected, body)
    except StaleRevisionError as exc:
        raise _stale(mission_id, exc, expected) from None
    response.headers["ETag"] = etag(row.id, row.revision)
    return mission_payload(row)


@router.get("/{mission_id}/export")
def export_mission(
    mission_id: str,
    store: StoreDep,
    format: Annotated[str, Query(description=", ".join(missionio.EXPORT_FORMATS))] = "json",
) -> Response:
    """Download the mission in one format; X-Weed-Dropped lists what the format cannot hold."""
    row = _get_row(store, mission_id)
    result = missionio.export(Mission.model_validate(row.body), format)
    filename = _safe_filename(row.name) + result.extension
    headers = {
        "Content-Disposition": f'attachment; filename="{filename}"',
        "ETag": etag(row.id, row.revision),
    }
    if result.dropped:
        headers["X-Weed-Dropped"] = json.dumps(result.dropped)
        headers["Access-Control-Expose-Headers"] = "X-Weed-Dropped"
    return Response(result.data, media_type=result.media_type, headers=headers)
