"""Missions: CRUD with every revision kept, optimistic concurrency, import, export, checks."""

from __future__ import annotations

import asyncio
import dataclasses
import json
import re
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Header, Path, Query, Request, Response

from app import missionio, runviewcache
from app.bodies import (
    MISSION_REQUEST_BODY,
    Prepared,
    prepare_file,
    read_mission,
    validate_request,
)
from app.cache import Current, ResponseCache
from app.conditional import AnswerResponse, answer, json_bytes
from app.deps import CacheDep, JobsDep, PlansDep, SettingsDep, StoreDep, get_cache, get_store
from app.errors import ApiError, not_found
from app.limits import check_mission_size
from app.openapi import refuse_other_methods
from app.parsepool import ParsePool
from app.schemas import MissionOut, MissionSummary
from app.store import MissionRow, NotFoundError, StaleRevisionError, Store, mission_counts
from app.uploads import multipart_openapi, receive_upload
from weed_core.mission import Mission

router = APIRouter(prefix="/api/missions", tags=["missions"])
# Ahead of /{mission_id}, which would take GET /api/missions/import as a mission id.
refuse_other_methods(router, "/import", {"POST"})
refuse_other_methods(router, "/validate", {"POST"})

SQLITE_INT_MAX = 2**63 - 1  # the largest integer SQLite binds; a larger one raised OverflowError

Revision = Annotated[
    int, Path(ge=1, le=SQLITE_INT_MAX, description="a revision number (1 is the first save)")
]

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
    if tag_id != ident or not rev.isdigit() or int(rev) > SQLITE_INT_MAX:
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


def payload_bytes(
    cache: ResponseCache, row: MissionRow, mission: Mission | None = None, **extra: Any
) -> bytes:
    """The serialized mission response, from the cache or made (and cached) now."""
    body = None if extra else cache.get(row.id, row.revision)
    if body is None:
        payload = {**mission_payload(row, mission), **extra}
        body = json.dumps(payload, separators=(",", ":"), allow_nan=False).encode()
        if not extra:
            cache.put(row.id, row.revision, body)
    return body


def json_response(body: bytes, row: MissionRow, status: int = 200) -> Response:
    """A JSON response carrying the revision's ETag."""
    return Response(
        body,
        status_code=status,
        media_type="application/json",
        headers={"ETag": etag(row.id, row.revision)},
    )


def _get_row(store: Store, ident: str) -> MissionRow:
    try:
        return store.get_mission(ident)
    except NotFoundError:
        raise not_found("mission", ident) from None


def _safe_filename(name: str) -> str:
    stem = re.sub(r"[^A-Za-z0-9._-]+", "-", name).strip("-.") or "mission"
    return stem[:80]


@router.get("", response_model=list[MissionSummary])
async def list_missions(request: Request) -> Response:
    """Every mission: id, name, revision, updated_at, route and waypoint counts."""
    store, cache = await get_store(request), await get_cache(request)  # hot path: app.deps
    generation = store.generation
    listed = cache.get_list(generation)
    if listed is None:
        # One indexed scan of a small table: cheaper inline than a hop to the thread pool.
        listed = cache.put_list(generation, json_bytes(store.list_missions()))
    # app.hotreads answers the next GETs from the cache until the next write, with answer() too.
    return AnswerResponse(answer(listed.body, listed.etag, request.headers.get("if-none-match")))


@router.post("", status_code=201, openapi_extra=MISSION_REQUEST_BODY, response_model=MissionOut)
async def create_mission(request: Request, store: StoreDep, cache: CacheDep) -> Response:
    """Store a new mission (native JSON) as revision 1."""
    posted = await read_mission(request)
    row = await asyncio.to_thread(store.create_mission_text, posted.text, posted.counts)
    body = posted.payload(row)
    cache.put(row.id, row.revision, body)
    return json_response(body, row, 201)


@router.post(
    "/validate",
    openapi_extra={
        "requestBody": {
            "required": True,
            "description": "a mission to check: any JSON is taken, its problems are the answer",
            "content": {"application/json": {"schema": {}}},
        }
    },
)
async def validate_mission(request: Request) -> dict[str, Any]:
    """Validate and check a mission without saving it (the editor's live checks)."""
    return await validate_request(request)


@router.post(
    "/import",
    status_code=201,
    responses={200: {"description": "merged into the mission ``into`` names: its next revision"}},
    openapi_extra=multipart_openapi(
        "a mission file: .mission.json, .geojson, .plan, .mission, .waypoints, .gpx, .kml or .kmz"
    ),
)
async def import_mission(
    request: Request,
    store: StoreDep,
    settings: SettingsDep,
    cache: CacheDep,
    polygons: Annotated[
        Literal["obstacle", "nogo", "geofence"],
        Query(description="what a polygon without a weed role becomes (GeoJSON, KML)"),
    ] = "obstacle",
    points: Annotated[
        Literal["route", "poi"],
        Query(description="what a file of points only becomes: a route or points of interest"),
    ] = "route",
    into: Annotated[
        str | None,
        Query(
            description="merge the file into this mission (a new revision; If-Match optional) "
            "instead of creating one",
            max_length=64,
        ),
    ] = None,
    if_match: IfMatch = None,
) -> Response:
    """Create a mission from an uploaded file in any supported format, or merge it into one.

    The response's ``changes`` (and ``notes``, the same as text) say what the import changed,
    dropped or interpreted, each with where it is in the file.
    """
    upload = await receive_upload(request, settings.data_dir / "tmp")
    filename = upload.filename
    try:
        data = await asyncio.to_thread(upload.path.read_bytes)
    finally:
        upload.discard()
    if not data:
        raise ApiError(
            400,
            f"{filename} is empty",
            problems=[{"file": filename, "item": "", "field": "", "message": "empty file"}],
        )
    pool: ParsePool = request.app.state.parse_pool
    if into is None:
        prepared = await pool.run(
            prepare_file, data, filename, settings.max_mission_json_bytes, polygons, points
        )
        row = await asyncio.to_thread(
            store.create_mission_text, prepared.text, prepared.counts, source=filename
        )
        return json_response(prepared.payload(row), row, 201)
    try:
        base = await asyncio.to_thread(store.get_mission, into)
    except NotFoundError:
        raise not_found("mission", into) from None
    expected = _expected_revision(into, if_match, store) if if_match else base.revision
    prepared = await pool.run(
        prepare_file, data, filename, settings.max_mission_json_bytes, polygons, points, base.body
    )
    return await asyncio.to_thread(_save_prepared, store, cache, into, expected, prepared)


def _save_prepared(
    store: Store, cache: ResponseCache, mission_id: str, expected: int, posted: Prepared
) -> Response:
    """Store a prepared mission as the revision after ``expected``; 412 if that is stale."""
    try:
        row = store.save_mission_text(mission_id, expected, posted.text, posted.counts)
    except NotFoundError:
        raise not_found("mission", mission_id) from None
    except StaleRevisionError as exc:
        raise _stale(mission_id, exc, expected) from None
    body = posted.payload(row)
    cache.put(row.id, row.revision, body)
    return json_response(body, row)


@router.get("/{mission_id}", response_model=MissionOut)
async def get_mission(mission_id: str, request: Request) -> Response:
    """The current revision with its checks and estimate."""
    store, cache = await get_store(request), await get_cache(request)  # hot path: app.deps
    # Taken before the database is read, so the entry below is never older than it says.
    generation = store.generation
    revision = _current(store, mission_id)
    body = cache.get(mission_id, revision)
    if body is None:
        row = await asyncio.to_thread(_get_row, store, mission_id)
        revision = row.revision
        body = await asyncio.to_thread(payload_bytes, cache, row)
    tag = etag(mission_id, revision)
    # app.hotreads answers the next GETs of this revision from here until the next write.
    cache.put_current(mission_id, generation, Current(revision, body, tag))
    return AnswerResponse(answer(body, tag, request.headers.get("if-none-match")))


@router.put("/{mission_id}", openapi_extra=MISSION_REQUEST_BODY, response_model=MissionOut)
async def save_mission(
    mission_id: str,
    request: Request,
    store: StoreDep,
    cache: CacheDep,
    if_match: IfMatch = None,
) -> Response:
    """Save a new revision; 412 if the If-Match revision is not the current one."""
    required = _require_if_match(if_match)
    posted = await read_mission(request)
    return await asyncio.to_thread(_save, store, cache, mission_id, required, posted)


def _save(
    store: Store, cache: ResponseCache, mission_id: str, if_match: str, posted: Prepared
) -> Response:
    expected = _expected_revision(mission_id, if_match, store)
    return _save_prepared(store, cache, mission_id, expected, posted)


@router.delete("/{mission_id}")
def delete_mission(
    mission_id: str,
    store: StoreDep,
    jobs: JobsDep,
    settings: SettingsDep,
    cache: CacheDep,
    plans: PlansDep,
    if_match: IfMatch = None,
) -> dict[str, Any]:
    """Delete a mission with its revisions, runs, run logs and plans (If-Match optional)."""
    expected = _expected_revision(mission_id, if_match, store) if if_match else None
    try:
        runs = store.delete_mission(mission_id, expected)
    except NotFoundError:
        raise not_found("mission", mission_id) from None
    except StaleRevisionError as exc:
        raise _stale(mission_id, exc, expected or 0) from None
    cache.forget(mission_id)
    plans.cancel_mission(mission_id)  # their rows went with the mission: nobody reads them
    for run_id in runs:
        jobs.cancel(run_id)
        path = settings.runs_dir / f"{run_id}.mcap"
        runviewcache.forget(path)
        path.unlink(missing_ok=True)
    return {"id": mission_id, "deleted": True, "runs_deleted": runs}


@router.get("/{mission_id}/revisions")
def list_revisions(mission_id: str, store: StoreDep) -> list[dict[str, Any]]:
    """Every saved revision: revision, saved_at, name (newest first)."""
    try:
        return store.list_revisions(mission_id)
    except NotFoundError:
        raise not_found("mission", mission_id) from None


@router.get("/{mission_id}/revisions/{revision}")
def get_revision(mission_id: str, revision: Revision, store: StoreDep) -> dict[str, Any]:
    """The mission JSON of one revision."""
    _current(store, mission_id)
    try:
        return store.get_revision(mission_id, revision)
    except NotFoundError:
        raise ApiError(404, f"mission {mission_id!r} has no revision {revision}") from None


@router.post("/{mission_id}/revisions/{revision}/restore", response_model=MissionOut)
def restore_revision(
    mission_id: str,
    revision: Revision,
    store: StoreDep,
    cache: CacheDep,
    settings: SettingsDep,
    if_match: IfMatch = None,
) -> Response:
    """Save an old revision again as the newest one (413 if it is over today's size limit)."""
    expected = _expected_revision(mission_id, _require_if_match(if_match), store)
    try:
        body = store.get_revision(mission_id, revision)
    except NotFoundError:
        raise ApiError(404, f"mission {mission_id!r} has no revision {revision}") from None
    text = json.dumps(body, separators=(",", ":"))
    # The limit may have been lowered since the revision was saved: keep the size policy.
    check_mission_size(len(text.encode()), settings.max_mission_json_bytes)
    try:
        row = store.save_mission_text(mission_id, expected, text, mission_counts(body))
    except StaleRevisionError as exc:
        raise _stale(mission_id, exc, expected) from None
    row = dataclasses.replace(row, body=body)
    return json_response(payload_bytes(cache, row), row)


MAX_DROPPED_HEADER = 4000  # bytes: proxies and browsers refuse much longer headers


def dropped_header(dropped: list[str]) -> str:
    """The dropped list as a JSON header value, shortened to fit with a count of the rest."""
    kept = list(dropped)
    text = json.dumps(kept)
    while len(text) > MAX_DROPPED_HEADER and len(kept) > 1:
        kept = kept[: len(kept) // 2]
        text = json.dumps([*kept, f"... and {len(dropped) - len(kept)} more"])
    return text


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
        headers["X-Weed-Dropped"] = dropped_header(result.dropped)
        headers["Access-Control-Expose-Headers"] = "X-Weed-Dropped"
    return Response(result.data, media_type=result.media_type, headers=headers)
