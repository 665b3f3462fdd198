"""Plans: generate a survey plan of a mission as a job, follow it, cancel it, accept a candidate.

``POST /api/missions/{id}/plans`` takes ``weed plan``'s options as JSON and starts the job on
the mission's current revision (202); ``GET /api/plans/{id}`` answers its status and progress
and, once made, the ``weed plan --json`` keys with each candidate's mission; a plan the planner
refused for its input (no reachable free space, a start inside an obstacle...) answers 422
naming the item and field. ``POST /api/plans/{id}/accept`` saves one candidate as the mission's
next revision, under the mission routes' If-Match rules (428 without it, 412 when stale).
"""

from __future__ import annotations

import asyncio
import json
from typing import Any

from fastapi import APIRouter, Request, Response

from app.bodies import prepare_body
from app.deps import CacheDep, PlansDep, SettingsDep, StoreDep
from app.errors import ApiError, not_found
from app.parsepool import ParsePool
from app.plan_schemas import AcceptRequest, PlanCancelOut, PlanCreated, PlanOut, PlanRequest
from app.planjob import PlanLimitError
from app.routers.missions import (
    IfMatch,
    _current,
    _expected_revision,
    _require_if_match,
    _stale,
    json_response,
)
from app.schemas import MissionOut
from app.store import NotFoundError, StaleRevisionError, Store
from app.store_plans import PLAN_ACTIVE

router = APIRouter(prefix="/api", tags=["plans"])


def _plan(store: Store, ident: str) -> dict[str, Any]:
    try:
        return store.get_plan(ident)
    except NotFoundError:
        raise not_found("plan", ident) from None


def _too_many(limit: int) -> ApiError:
    return ApiError(
        429,
        f"{limit} plans are already being made (WEED_PLANS_AT_ONCE); cancel one or wait until"
        " one finishes",
        headers={"Retry-After": "5"},
    )


@router.post("/missions/{mission_id}/plans", status_code=202)
def start_plan(
    mission_id: str, options: PlanRequest, store: StoreDep, runner: PlansDep
) -> PlanCreated:
    """Start planning the mission's current revision with ``weed plan``'s options."""
    try:
        row = store.get_mission(mission_id)
    except NotFoundError:
        raise not_found("mission", mission_id) from None
    if runner.active >= runner.limit:
        raise _too_many(runner.limit)
    opts = options.model_dump()
    ident = store.create_plan(mission_id, row.revision, opts)
    try:
        # The stored body as it is: the child validates it, so a large mission does not hold
        # a server thread for a validation the process does again anyway.
        runner.start(ident, mission_id, row.body, opts)
    except PlanLimitError:
        store.finish_plan_if_active(ident, "failed", error="too many plans at once")
        raise _too_many(runner.limit) from None
    except RuntimeError:  # the service is stopping
        store.finish_plan_if_active(ident, "interrupted", error="the service is stopping")
        raise ApiError(503, "the service is stopping", headers={"Retry-After": "10"}) from None
    return PlanCreated(
        id=ident, status="queued", mission_id=mission_id, mission_revision=row.revision
    )


@router.get("/plans/{plan_id}", response_model=PlanOut)
def get_plan(plan_id: str, store: StoreDep, runner: PlansDep) -> dict[str, Any]:
    """Status and progress; once completed the ``weed plan --json`` keys, candidates' missions.

    A plan refused for its input answers 422 with the problem (item, field, message).
    """
    plan = _plan(store, plan_id)
    live = runner.live(plan_id)
    if live is not None and plan["status"] in PLAN_ACTIVE:
        plan["progress"], plan["message"] = live.progress, live.message
        plan["status"] = live.status
    if plan["status"] == "failed" and plan["problems"]:
        problems = [{"file": "mission", **p} for p in plan["problems"]]
        raise ApiError(
            422,
            plan["error"] or "the plan was refused",
            problems=problems,
            id=plan_id,
            plan_status="failed",
        )
    out = {k: plan[k] for k in PlanOut.model_fields if k in plan}
    out.update(plan["result"] or {})
    return out


@router.post("/plans/{plan_id}/cancel")
def cancel_plan(plan_id: str, store: StoreDep, runner: PlansDep) -> PlanCancelOut:
    """Stop a plan being made within a second or two (409 once it has ended)."""
    plan = _plan(store, plan_id)
    # The stored status first: a plan just ended is stored before the runner forgets it.
    if plan["status"] not in PLAN_ACTIVE or not runner.cancel(plan_id):
        raise ApiError(409, f"plan {plan_id!r} is {plan['status']}, not being made")
    return PlanCancelOut(id=plan_id, status="cancelling")


@router.post("/plans/{plan_id}/accept", response_model=MissionOut)
async def accept_plan(
    plan_id: str,
    accept: AcceptRequest,
    request: Request,
    store: StoreDep,
    cache: CacheDep,
    settings: SettingsDep,
    if_match: IfMatch = None,
) -> Response:
    """Save candidate ``candidate`` as the mission's next revision (the mission's answer).

    If-Match names the revision being replaced, as for ``PUT /api/missions/{id}``; 409 when
    the plan has not completed, or was made from another revision than the current one.
    """
    required = _require_if_match(if_match)
    plan = await asyncio.to_thread(_plan, store, plan_id)
    if plan["status"] != "completed" or not plan["result"]:
        raise ApiError(
            409, f"plan {plan_id!r} is {plan['status']}: only a completed plan is accepted"
        )
    candidates = plan["result"]["candidates"]
    if accept.candidate >= len(candidates):
        message = f"candidate {accept.candidate}: the plan has candidates 0..{len(candidates) - 1}"
        problem = {"file": "body", "item": "body", "field": "candidate", "message": message}
        raise ApiError(422, message, problems=[problem])
    mission_id = plan["mission_id"]
    expected = await asyncio.to_thread(_expected_revision, mission_id, required, store)
    current = await asyncio.to_thread(_current, store, mission_id)
    if expected != current:  # as a PUT of a stale revision: 412 with the current one
        raise _stale(mission_id, StaleRevisionError(current), expected)
    if expected != plan["mission_revision"]:
        raise ApiError(
            409,
            f"plan {plan_id!r} was made from revision {plan['mission_revision']} of mission "
            f"{mission_id!r}, not from revision {expected}: generate the plan again",
            current_revision=expected,
        )
    raw = json.dumps(candidates[accept.candidate]["mission"], separators=(",", ":")).encode()
    pool: ParsePool = request.app.state.parse_pool
    prepared = await pool.run(prepare_body, raw, settings.max_mission_json_bytes)
    try:
        row = await asyncio.to_thread(
            store.save_mission_text, mission_id, expected, prepared.text, prepared.counts
        )
    except NotFoundError:
        raise not_found("mission", mission_id) from None
    except StaleRevisionError as exc:
        raise _stale(mission_id, exc, expected) from None
    await asyncio.to_thread(store.update_plan, plan_id, accepted_revision=row.revision)
    body = prepared.payload(row)
    cache.put(row.id, row.revision, body)
    return json_response(body, row)
