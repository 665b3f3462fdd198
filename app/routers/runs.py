"""Runs: start a simulation, follow it, cancel it, fetch its log; history per mission."""

from __future__ import annotations

import asyncio
import json
import secrets
from collections.abc import AsyncIterator, Callable
from typing import Annotated, Any, TypeVar

from fastapi import APIRouter, Body, Path, Query, Request
from fastapi.responses import FileResponse, Response, StreamingResponse
from pydantic import BaseModel, ConfigDict, Field, StrictInt

from app import runfiles, runimages, runimport, runviewcache, runviews
from app.deps import JobsDep, SettingsDep, StoreDep
from app.errors import ApiError, not_found
from app.importpool import ImportPool
from app.importtasks import import_log
from app.jobs import QueueFullError
from app.openapi import refuse_other_methods
from app.settings import Settings
from app.store import NotFoundError, Store, new_id, now_iso
from app.uploads import Upload, multipart_openapi, receive_upload

router = APIRouter(prefix="/api", tags=["runs"])
T = TypeVar("T")
# Ahead of /runs/{run_id}, which would take GET /api/runs/import as a run id.
refuse_other_methods(router, "/runs/import", {"POST"})


class RunRequest(BaseModel):
    """What a new run may specify."""

    model_config = ConfigDict(extra="forbid")

    # Strict: JSON false or 1.5 is not a seed (lax mode took false as 0).
    seed: StrictInt | None = Field(
        None, ge=0, le=2**63 - 1, description="random seed; None: random"
    )


def log_path(settings: Settings, run_id: str) -> Any:
    """Where a run's MCAP log lives (run ids are generated here, never taken from a client)."""
    return settings.runs_dir / f"{run_id}.mcap"


def _run(store: Store, run_id: str) -> dict[str, Any]:
    try:
        return store.get_run(run_id)
    except NotFoundError:
        raise not_found("run", run_id) from None


@router.post("/missions/{mission_id}/runs", status_code=202)
async def start_run(
    mission_id: str,
    store: StoreDep,
    jobs: JobsDep,
    settings: SettingsDep,
    request: Annotated[RunRequest | None, Body()] = None,
) -> dict[str, Any]:
    """Queue a simulation of the mission's current revision; 503 when the queue is full."""
    try:
        row = store.get_mission(mission_id)
    except NotFoundError:
        raise not_found("mission", mission_id) from None
    seed = request.seed if request is not None and request.seed is not None else None
    if seed is None:
        seed = secrets.randbelow(2**31)
    if jobs.queued + jobs.running >= jobs.queue_size:
        raise _queue_full(jobs.queue_size)
    run = store.create_run(mission_id, row.revision, seed, name=row.name)
    spec = {"mission": row.body, "seed": seed, "log_path": str(log_path(settings, run["id"]))}
    try:
        jobs.submit(run["id"], spec)
    except QueueFullError:
        store.delete_run(run["id"])
        raise _queue_full(jobs.queue_size) from None
    return {"id": run["id"], "status": "queued", "mission_id": mission_id, "seed": seed}


def _queue_full(size: int) -> ApiError:
    return ApiError(
        503,
        f"the run queue is full ({size} runs queued or running); try again when one finishes",
        headers={"Retry-After": "5"},
    )


@router.get("/missions/{mission_id}/runs")
def list_runs(mission_id: str, store: StoreDep) -> list[dict[str, Any]]:
    """The mission's runs, newest first."""
    try:
        store.current_revision(mission_id)
    except NotFoundError:
        raise not_found("mission", mission_id) from None
    return store.list_runs(mission_id)


@router.get("/runs/{run_id}")
def get_run(run_id: str, store: StoreDep, jobs: JobsDep) -> dict[str, Any]:
    """Status, progress, summary of one run."""
    run = _run(store, run_id)
    live = jobs.snapshot(run_id)
    if live is not None and run["status"] in ("queued", "running"):
        run.update(live)  # still queued or running: no outcome yet
    return run


@router.post("/runs/{run_id}/cancel")
def cancel_run(run_id: str, store: StoreDep, jobs: JobsDep) -> dict[str, Any]:
    """Ask a queued or running run to stop; a finished run is left as it is (409)."""
    run = _run(store, run_id)
    if not jobs.cancel(run_id):
        raise ApiError(409, f"run {run_id!r} is {run['status']}, not queued or running")
    return {"id": run_id, "status": "cancelling"}


@router.get("/runs/{run_id}/stream")
async def stream_run(run_id: str, store: StoreDep, jobs: JobsDep, request: Request) -> Any:
    """Server-sent events of {status, progress, sim_time_s} until the run ends (then outcome)."""
    run = _run(store, run_id)

    async def events() -> AsyncIterator[bytes]:
        last: dict[str, Any] = {}
        async for snap in jobs.watch(run_id):
            if await request.is_disconnected():
                return
            if not snap:
                yield b": keep-alive\n\n"
                continue
            last = snap
            yield f"event: progress\ndata: {json.dumps(snap)}\n\n".encode()
        # The run has ended (or was not active): the store has its final state.
        final = await asyncio.to_thread(store.get_run, run_id)
        snap = {k: final[k] for k in ("status", "progress", "sim_time_s")}
        if snap != last:
            yield f"event: progress\ndata: {json.dumps(snap)}\n\n".encode()
        # The end carries the mission's outcome: the job ending is not the mission succeeding.
        end = {**snap, "outcome": final["outcome"]}
        yield f"event: end\ndata: {json.dumps(end)}\n\n".encode()

    del run
    return StreamingResponse(
        events(),
        media_type="text/event-stream",
        headers={"Cache-Control": "no-cache", "X-Accel-Buffering": "no"},
    )


@router.get("/runs/{run_id}/log.mcap")
def download_log(run_id: str, store: StoreDep, settings: SettingsDep) -> FileResponse:
    """The run's MCAP log."""
    run = _run(store, run_id)
    path = log_path(settings, run_id)
    if not path.is_file():
        raise ApiError(404, f"run {run_id!r} ({run['status']}) has no log")
    return FileResponse(
        path,
        media_type="application/octet-stream",
        filename=f"weed-run-{run_id}.mcap",
    )


MaxPoints = Annotated[int, Query(ge=2, le=200_000, description="decimate to at most this many")]


def _run_log(store: Store, settings: Settings, run_id: str) -> tuple[dict[str, Any], Any]:
    run = _run(store, run_id)
    path = log_path(settings, run_id)
    if not path.is_file():
        raise ApiError(404, f"run {run_id!r} ({run['status']}) has no log")
    return run, path


def _readable(run_id: str, path: Any, settings: Settings, read: Callable[[], T]) -> T:
    """``read()``, with a log that cannot be parsed answered 422."""
    try:
        return read()
    except ApiError:
        raise
    except Exception as exc:
        message = runimport.public_message(exc, path, settings.data_dir)
        raise ApiError(422, f"the log of run {run_id!r} cannot be read: {message}") from exc


def _view(run_id: str, path: Any, settings: Settings, make: Callable[[], bytes]) -> Response:
    """A run view's cached JSON bytes (app.runviewcache), sent as they are."""
    return Response(_readable(run_id, path, settings, make), media_type="application/json")


@router.get("/runs/{run_id}/trajectory", response_model=dict[str, Any])
def trajectory(
    run_id: str,
    store: StoreDep,
    settings: SettingsDep,
    tolerance_m: Annotated[float, Query(gt=0, le=1000)] = runviews.DEFAULT_TOLERANCE_M,
) -> Response:
    """GeoJSON: the simplified track, the planned routes and the events as points."""
    run, path = _run_log(store, settings, run_id)
    return _view(
        run_id, path, settings, lambda: runviewcache.trajectory(store, run, path, tolerance_m)
    )


@router.get("/runs/{run_id}/series", response_model=dict[str, Any])
def series(
    run_id: str, store: StoreDep, settings: SettingsDep, max_points: MaxPoints = 2000
) -> Response:
    """Speed, module angles, driver temperatures, derating and k over time, for the plots."""
    run, path = _run_log(store, settings, run_id)
    return _view(run_id, path, settings, lambda: runviewcache.series(run, path, max_points))


@router.get("/runs/{run_id}/track", response_model=dict[str, Any])
def track(
    run_id: str, store: StoreDep, settings: SettingsDep, max_points: MaxPoints = 5000
) -> Response:
    """Time, latitude, longitude and yaw, for the time slider."""
    run, path = _run_log(store, settings, run_id)
    return _view(run_id, path, settings, lambda: runviewcache.track(run, path, max_points))


@router.get("/runs/{run_id}/images")
def list_images(run_id: str, store: StoreDep, settings: SettingsDep) -> dict[str, Any]:
    """The camera images of an imported log, each with where it was taken (lat, lon, heading)."""
    run, path = _run_log(store, settings, run_id)
    data = _readable(run_id, path, settings, lambda: runfiles.load_for_views(path, run))
    base = f"/api/runs/{run_id}/images"
    return {"images": runimages.list_images(log_path(settings, run_id), data, base)}


@router.get("/runs/{run_id}/images/{n}", response_class=Response)
def get_image(
    run_id: str, n: Annotated[int, Path(ge=0, le=100_000)], store: StoreDep, settings: SettingsDep
) -> Response:
    """One camera image of the run, as it was logged (JPEG, PNG, ...)."""
    run = _run(store, run_id)
    path = log_path(settings, run_id)
    if not path.is_file():
        raise ApiError(404, f"run {run_id!r} ({run['status']}) has no log")
    media_type, data = runimages.image(path, n)
    return Response(data, media_type=media_type, headers={"Cache-Control": "max-age=86400"})


@router.get("/runs/{run_id}/comparison", response_model=dict[str, Any])
def comparison(
    run_id: str,
    store: StoreDep,
    settings: SettingsDep,
    route: Annotated[str | None, Query(max_length=200, description="route id or index")] = None,
    other: Annotated[
        str | None,
        Query(alias="with", max_length=100, description="a second run of the mission"),
    ] = None,
) -> Response:
    """The run against its plan: cross-track error, time per leg, stops, zig-zag index.

    With ``with=<run id>`` both runs side by side (a real run and its simulation), and how far
    and where the first departs from the second.
    """
    from weed_core.runlog.compare import CompareError

    run, path = _run_log(store, settings, run_id)
    second = None
    if other is not None:  # its own 404 or 422 names it
        second = _run_log(store, settings, other)
        _readable(other, second[1], settings, lambda: runfiles.load_for_views(second[1], second[0]))

    def make() -> bytes:
        try:
            return runviewcache.comparison(store, run, path, route, second)
        except CompareError as exc:  # the log was read: the plan is what does not fit
            raise ApiError(422, f"run {run_id!r}: {exc}") from None

    return _view(run_id, path, settings, make)


@router.post(
    "/runs/import",
    status_code=201,
    openapi_extra=multipart_openapi(
        "a run log: our MCAP, a Foxglove MCAP, a ROS 2 MCAP (cdr), a zip of a rosbag2 folder, "
        "a rosbag2 .db3 (with the metadata field) or a ROS 1 .bag",
        {
            "mission_id": "optional: list the run under this mission (and use its origin)",
            "topics": "optional, ROS logs: role=topic pairs (roles gps, pose, tf, imu, range, "
            "image), e.g. gps=/fix pose=/odom; default: topics found by type",
            "metadata": "optional: the metadata.yaml text of an uploaded rosbag2 .db3",
            "typestore": "optional, rosbag2 bags that store no message definitions (before "
            "Iron): the ROS 2 distro to decode them with, e.g. ros2_humble; default: the "
            "distro the bag's metadata names, else the newest LTS",
        },
    ),
)
async def import_run(request: Request, store: StoreDep, settings: SettingsDep) -> dict[str, Any]:
    """Store an uploaded log as a run with status ``imported`` that replays like any run."""
    upload = await receive_upload(request, settings.data_dir / "tmp")
    try:
        mission_id = upload.fields.get("mission_id") or None
        mission = None
        if mission_id is not None:
            try:
                row = await asyncio.to_thread(store.get_mission, mission_id)
            except NotFoundError:
                raise not_found("mission", mission_id) from None
            mission = row.body
        if upload.size == 0:
            raise _bad_log(upload.filename, "the file is empty")
        ident = new_id()
        dest = log_path(settings, ident)
        # A worker process of its own, under the import caps (app.importpool): saves and
        # /api/health never wait behind it.
        pool: ImportPool = request.app.state.import_pool
        done = await pool.run(
            import_log,
            upload.path,
            dest,
            upload.filename,
            upload.fields,
            mission,
            settings.data_dir / "tmp",
        )
    finally:
        upload.discard()
    run = await asyncio.to_thread(_insert_imported, store, ident, mission_id, upload, done)
    if done["notes"] is not None:
        run["import"] = done["notes"]
    return run


_bad_log = runimport.bad_log


def _insert_imported(
    store: Store, ident: str, mission_id: str | None, upload: Upload, done: dict[str, Any]
) -> dict[str, Any]:
    store.create_run(
        mission_id,
        None,
        done["seed"],
        status="imported",
        source=done["source"],
        name=upload.filename,
        ident=ident,
    )
    store.update_run(
        ident,
        progress=1.0,
        sim_time_s=done["duration_s"],
        started_at=now_iso(),
        finished_at=now_iso(),
        summary=done["summary"],
    )
    return store.get_run(ident)
