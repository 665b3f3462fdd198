"""Campaigns: start one on a mission, follow it, read its runs and failures, cancel, replay one."""

from __future__ import annotations

import csv
import io
from collections.abc import Iterator
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Query
from fastapi.responses import Response

from app.campaign_schemas import (
    CampaignCreated,
    CampaignOut,
    CampaignRequest,
    CampaignRunOut,
    CancelOut,
    FailureCollection,
    ReplayRunOut,
)
from app.campaigns import (
    CampaignLimitError,
    CampaignRunner,
    spec_from,
    stored_progress,
    summary_of_rows,
)
from app.deps import CampaignsDep, JobsDep, SettingsDep, StoreDep
from app.errors import ApiError, not_found
from app.jobs import QueueFullError
from app.routers.runs import log_path
from app.store import SQLITE_INT_MAX, NotFoundError, Store
from app.store_campaigns import CAMPAIGN_ACTIVE
from weed_core.campaign import CampaignSpec, RunRow, check_vary, csv_columns, csv_record, parse_vary
from weed_core.mission import Mission

router = APIRouter(prefix="/api", tags=["campaigns"])


RETRY = {"Retry-After": "5"}


def _errors(**codes: str) -> dict[int | str, dict[str, Any]]:
    """OpenAPI entries of the errors a route answers beyond 404/422 (the common error body)."""
    body = {"application/json": {"schema": {"type": "object", "required": ["detail"]}}}
    return {int(code[1:]): {"description": text, "content": body} for code, text in codes.items()}


def _campaign(store: Store, ident: str) -> dict[str, Any]:
    try:
        return store.get_campaign(ident)
    except NotFoundError:
        raise not_found("campaign", ident) from None


def _mission_of(store: Store, campaign: dict[str, Any]) -> Mission:
    body = store.get_revision(campaign["mission_id"], int(campaign["mission_revision"]))
    return Mission.model_validate(body)


def _vary_problems(mission: Mission, vary: list[str]) -> list[dict[str, Any]]:
    problems = []
    for i, text in enumerate(vary):
        try:
            check_vary(mission, parse_vary(text))
        except ValueError as exc:
            problems.append(
                {"file": "body", "item": f"vary[{i}]", "field": "", "message": str(exc)}
            )
    return problems


@router.post(
    "/missions/{mission_id}/campaigns",
    status_code=202,
    responses=_errors(
        e429="WEED_CAMPAIGNS_AT_ONCE campaigns are running; see Retry-After",
        e503="the service is stopping",
    ),
)
def start_campaign(
    mission_id: str,
    request: CampaignRequest,
    store: StoreDep,
    runner: CampaignsDep,
    settings: SettingsDep,
) -> CampaignCreated:
    """Start a campaign on the mission's current revision: ``runs`` runs, seeds ``seed + i``."""
    try:
        row = store.get_mission(mission_id)
    except NotFoundError:
        raise not_found("mission", mission_id) from None
    if request.runs > settings.campaign_max_runs:
        raise ApiError(
            422,
            f"a campaign may have at most {settings.campaign_max_runs} runs, not {request.runs}",
            problems=[
                {
                    "file": "body",
                    "item": "body",
                    "field": "runs",
                    "message": f"at most {settings.campaign_max_runs} (WEED_CAMPAIGN_MAX_RUNS)",
                }
            ],
        )
    mission = Mission.model_validate(row.body)
    problems = _vary_problems(mission, request.vary)
    if problems:
        first = problems[0]
        raise ApiError(422, f"{first['item']}: {first['message']}", problems=problems)
    try:
        spec = spec_from({"runs": request.runs, "seed": request.seed, "vary": request.vary})
    except ValueError as exc:  # what only the whole spec shows: a key given twice
        problem = {"file": "body", "item": "vary", "field": "", "message": str(exc)}
        raise ApiError(422, str(exc), problems=[problem]) from None
    if store.count_active_campaigns() >= settings.campaigns_at_once:
        raise _too_many(settings.campaigns_at_once)
    campaign = store.create_campaign(
        mission_id, row.revision, row.name, request.runs, request.seed, request.vary
    )
    try:
        runner.start(campaign, spec, mission)
    except CampaignLimitError:
        store.finish_campaign_if_active(campaign["id"], "failed", error="too many campaigns")
        raise _too_many(settings.campaigns_at_once) from None
    except RuntimeError:  # the service is stopping
        store.finish_campaign_if_active(campaign["id"], "interrupted", error="service stopping")
        raise ApiError(503, "the service is stopping", headers={"Retry-After": "10"}) from None
    return CampaignCreated(
        id=campaign["id"], status="queued", mission_id=mission_id, runs=request.runs
    )


def _too_many(limit: int) -> ApiError:
    return ApiError(
        429,
        f"{limit} campaigns are already queued or running (WEED_CAMPAIGNS_AT_ONCE);"
        " cancel one or wait until one finishes",
        headers={"Retry-After": "10"},
    )


def _out(store: Store, runner: CampaignRunner, campaign: dict[str, Any]) -> CampaignOut:
    live = runner.live(campaign["id"])
    if live is not None and campaign["status"] in CAMPAIGN_ACTIVE:
        progress = live.progress()
    else:
        progress = stored_progress(campaign)
    summary = campaign["summary"]
    if live is not None and campaign["status"] in CAMPAIGN_ACTIVE:
        summary = runner.live_summary(
            campaign["id"],
            lambda: summary_of_rows(store, campaign, _mission_of(store, campaign)),
        )
    elif summary is None and campaign["status"] not in CAMPAIGN_ACTIVE and campaign["done"]:
        # Interrupted by a restart: summarize the rows it kept, once.
        summary = summary_of_rows(store, campaign, _mission_of(store, campaign))
        store.update_campaign(campaign["id"], summary=summary)
    fields = {k: v for k, v in campaign.items() if k in CampaignOut.model_fields}
    return CampaignOut(**{**fields, "progress": progress, "summary": summary})


@router.get("/missions/{mission_id}/campaigns")
def list_campaigns(mission_id: str, store: StoreDep, runner: CampaignsDep) -> list[CampaignOut]:
    """The mission's campaigns, newest first, with their summaries (for comparing them)."""
    try:
        store.current_revision(mission_id)
    except NotFoundError:
        raise not_found("mission", mission_id) from None
    return [_out(store, runner, c) for c in store.list_campaigns(mission_id)]


@router.get("/campaigns/{campaign_id}")
def get_campaign(campaign_id: str, store: StoreDep, runner: CampaignsDep) -> CampaignOut:
    """Status, progress (runs done, success so far, ETA) and, once ended, the summary."""
    return _out(store, runner, _campaign(store, campaign_id))


@router.get(
    "/campaigns/{campaign_id}/runs",
    responses={200: {"content": {"text/csv": {"schema": {"type": "string"}}}}},
)
def campaign_runs(
    campaign_id: str,
    store: StoreDep,
    format: Annotated[Literal["json", "csv"], Query(description="json rows or a CSV file")] = (
        "json"
    ),
    after: Annotated[
        int | None,
        Query(
            ge=0,
            le=SQLITE_INT_MAX,
            description="only the rows stored after this `seq` (in the order stored), so a"
            " poller fetches what is new: pass the largest `seq` it has",
        ),
    ] = None,
) -> list[CampaignRunOut]:
    """The finished runs in index order (``?after=SEQ``: those stored since); ``?format=csv``."""
    campaign = _campaign(store, campaign_id)
    rows = store.iter_campaign_rows(campaign_id, after)
    if format == "csv":
        return _csv(campaign_id, rows, spec_from(campaign))  # type: ignore[return-value]
    return [CampaignRunOut.model_validate(r) for r in rows]


def _csv(campaign_id: str, rows: Iterator[dict[str, Any]], spec: CampaignSpec) -> Response:
    """The rows as the ``runs.csv`` of ``weed campaign --out`` (the core's columns)."""
    buf = io.StringIO()
    out = csv.writer(buf, lineterminator="\n")
    out.writerow(csv_columns(spec))
    for r in rows:
        out.writerow(csv_record(RunRow.from_dict(r), spec))
    return Response(
        buf.getvalue(),
        media_type="text/csv",
        headers={"Content-Disposition": f'attachment; filename="campaign-{campaign_id}-runs.csv"'},
    )


@router.get("/campaigns/{campaign_id}/failures")
def campaign_failures(campaign_id: str, store: StoreDep) -> FailureCollection:
    """GeoJSON points where the failed (and error) runs ended, each with its reason."""
    _campaign(store, campaign_id)
    features, unlocated = [], 0
    for r in store.iter_campaign_rows(campaign_id):
        if r["status"] == "completed":
            continue
        if r.get("end_lon") is None or r.get("end_lat") is None:
            unlocated += 1
            continue
        features.append(
            {
                "type": "Feature",
                "geometry": {"type": "Point", "coordinates": [r["end_lon"], r["end_lat"]]},
                "properties": {
                    "role": "failure",
                    "index": r["index"],
                    "seed": r["seed"],
                    "status": r["status"],
                    "reason": r.get("reason"),
                    "sim_time_s": r["sim_time_s"],
                },
            }
        )
    return FailureCollection.model_validate(
        {"type": "FeatureCollection", "features": features, "unlocated": unlocated}
    )


@router.post(
    "/campaigns/{campaign_id}/cancel", responses=_errors(e409="the campaign has already ended")
)
def cancel_campaign(campaign_id: str, store: StoreDep, runner: CampaignsDep) -> CancelOut:
    """Stop a running campaign within a second; its finished runs are kept (409 if ended)."""
    campaign = _campaign(store, campaign_id)
    if not runner.cancel(campaign_id):
        raise ApiError(409, f"campaign {campaign_id!r} is {campaign['status']}, not running")
    return CancelOut(id=campaign_id, status="cancelling")


@router.delete(
    "/campaigns/{campaign_id}",
    status_code=204,
    responses=_errors(e409="the campaign is queued or running: cancel it first"),
)
def delete_campaign(campaign_id: str, store: StoreDep) -> Response:
    """Delete an ended campaign and its rows (runs replayed from it stay, as ordinary runs)."""
    try:
        deleted = store.delete_campaign(campaign_id)
    except NotFoundError:
        raise not_found("campaign", campaign_id) from None
    if not deleted:
        raise ApiError(
            409,
            f"campaign {campaign_id!r} is still running: cancel it first, then delete it"
            " once it has stopped (within a second)",
        )
    return Response(status_code=204)


@router.post(
    "/campaigns/{campaign_id}/runs/{index}/replay",
    status_code=202,
    responses=_errors(
        e409="the campaign's mission revision no longer exists",
        e503="the run queue is full; see Retry-After",
    ),
)
async def replay_campaign_run(
    campaign_id: str, index: int, store: StoreDep, jobs: JobsDep, settings: SettingsDep
) -> ReplayRunOut:
    """Re-simulate run ``index`` (same seed, parameters and world) as an ordinary run with a log."""
    campaign = _campaign(store, campaign_id)
    if not 0 <= index < int(campaign["runs"]):
        raise ApiError(404, f"campaign {campaign_id!r} has runs 0..{campaign['runs'] - 1}")
    try:
        body = store.get_revision(campaign["mission_id"], int(campaign["mission_revision"]))
    except NotFoundError:
        raise ApiError(409, "the campaign's mission revision no longer exists") from None
    seed = int(campaign["seed"]) + index
    if jobs.queued + jobs.running >= jobs.queue_size:
        raise ApiError(503, "the run queue is full; try again when a run finishes", headers=RETRY)
    name = f"{campaign['name']} · campaign {campaign_id} run {index}"
    run = store.create_run(
        campaign["mission_id"], int(campaign["mission_revision"]), seed, name=name
    )
    spec = {
        "mission": body,
        "seed": seed,
        "log_path": str(log_path(settings, run["id"])),
        "campaign": {
            "runs": int(campaign["runs"]),
            "seed": int(campaign["seed"]),
            "vary": list(campaign["vary"]),
            "index": index,
        },
    }
    try:
        jobs.submit(run["id"], spec)
    except QueueFullError:
        store.delete_run(run["id"])
        raise ApiError(
            503, "the run queue is full; try again when a run finishes", headers=RETRY
        ) from None
    return ReplayRunOut(
        id=run["id"],
        status="queued",
        mission_id=campaign["mission_id"],
        seed=seed,
        campaign_id=campaign_id,
        index=index,
    )
