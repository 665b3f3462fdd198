"""Plans over HTTP against a real server: plan, poll, accept, cancel, bad options, refusals."""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
from api_server import Server, serving, start_server
from api_wait import get_json, poll
from mission_samples import box, ll

from tests.plan_contract import DESIGN_KEYS
from weed_core.mission import Mission
from weed_core.mission.estimate import estimate_mission
from weed_core.planner.evaluate import choose

FAST = {"candidates": 2, "backups": 1, "scan_points": 60}


def _pts(cx: float, cy: float, w: float, h: float) -> list[dict[str, float]]:
    return [p.model_dump() for p in box(cx, cy, w, h)]


def survey_mission(buildings: list[tuple[float, float, float, float]] = ()) -> dict[str, Any]:  # type: ignore[assignment]
    """A 300 m square around home with a house and two interest areas (values 2 and 1)."""
    return {
        "name": "plan-api",
        "origin": ll(0, 0).model_dump(),
        "routes": [{"id": "primary", "waypoints": [ll(10, 10).model_dump()]}],
        "obstacles": [
            {"id": f"house-{k}", "kind": "building", "height_m": 5, "points": _pts(*b)}
            for k, b in enumerate(buildings or [(60, 60, 20, 20)])
        ],
        "geofence": {"points": _pts(50, 50, 300, 300)},
        "interest_areas": [
            {"id": "market", "name": "market", "value": 2.0, "points": _pts(100, 120, 40, 40)},
            {"id": "yard", "value": 1.0, "points": _pts(-40, 120, 40, 30)},
        ],
        "survey": {"target_class": "person", "reserve_fraction": 0.1},
        "settings": {"time_budget_s": 900, "perfect_sensing": True},
    }


@pytest.fixture(scope="module")
def plan_server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    """A server of the module's own, without the example missions."""
    env = {"WEED_LOAD_EXAMPLES": "0", "WEED_PLANS_AT_ONCE": "2"}
    yield from serving(tmp_path_factory.mktemp("plans") / "data", env)


@pytest.fixture
def c(plan_server: Server) -> Iterator[httpx.Client]:
    with plan_server.client() as client:
        yield client


def _create(c: httpx.Client, doc: dict[str, Any]) -> tuple[str, str]:
    r = c.post("/api/missions", json=doc)
    assert r.status_code == 201, r.text
    return r.json()["id"], r.headers["etag"]


def _plan(c: httpx.Client, mid: str, options: dict[str, Any]) -> str:
    r = c.post(f"/api/missions/{mid}/plans", json=options)
    assert r.status_code == 202, r.text
    assert r.json()["status"] == "queued" and r.json()["mission_revision"] == 1
    ident: str = r.json()["id"]
    return ident


def _wait(c: httpx.Client, plan_id: str, timeout_s: float = 180.0) -> httpx.Response:
    """Poll the plan until it has ended (a 422 is a refused plan's end)."""
    return poll(
        lambda: c.get(f"/api/plans/{plan_id}"),
        lambda r: r.status_code != 200 or r.json()["status"] not in ("queued", "running"),
        f"plan {plan_id} did not end",
        timeout_s,
        0.2,
    )


def test_plan_poll_accept_makes_the_candidate_the_next_revision(c: httpx.Client) -> None:
    mid, tag = _create(c, survey_mission())
    plan_id = _plan(c, mid, FAST)
    seen = []
    done = poll(
        lambda: get_json(c, f"/api/plans/{plan_id}"),
        lambda p: seen.append(p["progress"]) or p["status"] not in ("queued", "running"),
        "the plan did not end",
        180.0,
        0.05,
    )
    assert done["status"] == "completed", done
    assert set(done) >= DESIGN_KEYS and done["progress"] == 1.0
    assert seen == sorted(seen)  # progress never goes back
    cands = done["candidates"]
    assert len(cands) == 2 and sum(x["chosen"] for x in cands) == 1
    assert cands[done["chosen"]]["chosen"] and done["candidate_points"]
    best = cands[done["chosen"]]
    assert best["estimate_s"] == done["estimate_s"] <= done["budget_s"] == 900
    assert 0 < done["coverage"] <= 1 and done["value_total"] == pytest.approx(3.0, rel=0.05)
    # The figures are the candidate mission's own: its estimate, its scans, its backups.
    planned = Mission.model_validate(best["mission"])
    assert estimate_mission(planned).total_time_s == pytest.approx(best["estimate_s"], abs=0.1)
    scans = [w for w in planned.routes[0].waypoints if w.scan is not None]
    assert len(scans) == best["scan_points"] and planned.routes[0].waypoints[0]
    assert [b["id"] for b in best["backups"]] == [r.id for r in planned.routes[1:]]
    # Each backup carries both figures, the --json summary's entries the same ones.
    for b, s in zip(best["backups"], done["backups"], strict=True):
        assert 0 <= b["detour_overlap"] <= 1 and 0 <= b["overlap"] <= 1
        assert (s["overlap"], s["detour_overlap"]) == (b["overlap"], b["detour_overlap"])

    other = 1 - done["chosen"]
    assert c.post(f"/api/plans/{plan_id}/accept", json={"candidate": other}).status_code == 428
    old = {"If-Match": f'"{mid}-7"'}
    stale = c.post(f"/api/plans/{plan_id}/accept", json={"candidate": other}, headers=old)
    assert stale.status_code == 412, stale.text
    bad = c.post(f"/api/plans/{plan_id}/accept", json={"candidate": 5}, headers={"If-Match": tag})
    assert bad.status_code == 422 and bad.json()["detail"]["problems"][0]["field"] == "candidate"
    r = c.post(f"/api/plans/{plan_id}/accept", json={"candidate": other}, headers={"If-Match": tag})
    assert r.status_code == 200, r.text
    assert r.headers["etag"] == f'"{mid}-2"' and r.json()["revision"] == 2
    assert r.json()["mission"] == cands[other]["mission"]
    saved = get_json(c, f"/api/missions/{mid}")
    assert saved["mission"] == cands[other]["mission"] and saved["revision"] == 2
    assert not [w for w in saved["checks"]["warnings"] if w.get("severity") == "error"]
    assert get_json(c, f"/api/plans/{plan_id}")["accepted_revision"] == 2
    # An ordinary revision: the one before it is still there to go back to.
    first = get_json(c, f"/api/missions/{mid}/revisions/1")["routes"]
    assert len(first) == 1 and len(first[0]["waypoints"]) == 1
    again = c.post(
        f"/api/plans/{plan_id}/accept", json={"candidate": 0}, headers={"If-Match": f'"{mid}-2"'}
    )
    assert again.status_code == 409 and "revision 1" in again.json()["detail"]["message"]


def test_cancel_stops_a_plan_and_health_stays_fast(c: httpx.Client) -> None:
    mid, _ = _create(c, survey_mission())
    # Evaluated by 200 campaign runs per candidate: minutes of work unless cancelled.
    plan_id = _plan(c, mid, {**FAST, "evaluate": 200})
    poll(
        lambda: get_json(c, f"/api/plans/{plan_id}"),
        lambda p: p["status"] == "running" and p["progress"] > 0.4,
        "the plan did not start evaluating",
        120.0,
        0.1,
    )
    t0 = time.monotonic()
    for _ in range(20):
        assert c.get("/api/health").status_code == 200
    assert time.monotonic() - t0 < 5
    r = c.post(f"/api/plans/{plan_id}/cancel")
    assert r.status_code == 200 and r.json()["status"] == "cancelling"
    ended = _wait(c, plan_id, 30.0)
    assert ended.status_code == 200 and ended.json()["status"] == "cancelled"
    assert ended.json()["candidates"] is None and ended.json()["estimate_s"] is None
    assert c.post(f"/api/plans/{plan_id}/cancel").status_code == 409
    refused = c.post(
        f"/api/plans/{plan_id}/accept", json={"candidate": 0}, headers={"If-Match": "*"}
    )
    assert refused.status_code == 409


def test_a_third_plan_at_once_is_refused_with_retry_after(c: httpx.Client) -> None:
    mid, _ = _create(c, survey_mission())
    long = {**FAST, "evaluate": 200}
    ids = [_plan(c, mid, long) for _ in range(2)]  # WEED_PLANS_AT_ONCE=2
    full = c.post(f"/api/missions/{mid}/plans", json=long)
    assert full.status_code == 429 and full.headers["retry-after"]
    assert "WEED_PLANS_AT_ONCE" in full.json()["detail"]["message"]
    for plan_id in ids:
        assert c.post(f"/api/plans/{plan_id}/cancel").status_code == 200
    for plan_id in ids:
        assert _wait(c, plan_id, 60.0).json()["status"] == "cancelled"
    assert c.post(f"/api/missions/{mid}/plans", json=FAST).status_code == 202


@pytest.mark.parametrize(
    ("options", "field"),
    [
        ({"backups": -1}, "backups"),
        ({"candidates": "3"}, "candidates"),
        ({"reserve": 1.0}, "reserve"),
        ({"target": "tank"}, "target"),
        ({"scan_points": 5000}, "scan_points"),
        ({"budget": 0}, "budget"),
        ({"speed": "fast"}, "speed"),
    ],
)
def test_bad_options_are_422_naming_the_field(
    c: httpx.Client, options: dict[str, Any], field: str
) -> None:
    mid, _ = _create(c, survey_mission())
    r = c.post(f"/api/missions/{mid}/plans", json=options)
    assert r.status_code == 422, r.text
    assert field in {p["field"] for p in r.json()["detail"]["problems"]}
    assert c.post("/api/missions/nope/plans", json={}).status_code == 404


def test_no_reachable_free_space_is_a_4xx_naming_the_item(c: httpx.Client) -> None:
    walls = [(0, 30, 70, 6), (0, -30, 70, 6), (30, 0, 6, 70), (-30, 0, 6, 70)]
    mid, _ = _create(c, survey_mission(walls))
    plan_id = _plan(c, mid, FAST)
    r = _wait(c, plan_id)
    assert r.status_code == 422, r.text
    detail = r.json()["detail"]
    assert detail["plan_status"] == "failed" and detail["id"] == plan_id
    assert "no candidate scan point is reachable from home" in detail["message"]
    problem = detail["problems"][0]
    assert (problem["item"], problem["field"]) == ("origin", "lat/lon")
    assert c.get(f"/api/missions/{mid}").json()["revision"] == 1  # nothing stored changed


def test_openapi_documents_the_plan_routes(c: httpx.Client) -> None:
    doc = get_json(c, "/openapi.json")
    paths = doc["paths"]
    assert "429" in paths["/api/missions/{mission_id}/plans"]["post"]["responses"]
    accept = paths["/api/plans/{plan_id}/accept"]["post"]
    assert {"409", "412", "428"} <= set(accept["responses"])
    assert any(p["name"] == "if-match" and p["required"] for p in accept["parameters"])
    assert "422" in paths["/api/plans/{plan_id}"]["get"]["responses"]
    assert "409" in paths["/api/plans/{plan_id}/cancel"]["post"]["responses"]


@pytest.mark.slow
def test_a_restart_marks_a_plan_in_progress_interrupted(tmp_path: Path) -> None:
    env = {"WEED_LOAD_EXAMPLES": "0"}
    server = start_server(tmp_path / "data", env)
    try:
        with server.client() as c:
            mid, _ = _create(c, survey_mission())
            plan_id = _plan(c, mid, {**FAST, "evaluate": 200})
            poll(
                lambda: get_json(c, f"/api/plans/{plan_id}"),
                lambda p: p["status"] == "running",
                "the plan did not start",
                120.0,
            )
    finally:
        server.stop(kill=True)
    server = start_server(tmp_path / "data", env)
    try:
        with server.client() as c:
            plan = get_json(c, f"/api/plans/{plan_id}")
            assert plan["status"] == "interrupted" and "stopped" in plan["error"]
            assert get_json(c, f"/api/missions/{mid}")["revision"] == 1
    finally:
        server.stop()


@pytest.mark.slow
def test_evaluate_fills_each_candidates_campaign_figures(c: httpx.Client) -> None:
    mid, _ = _create(c, survey_mission())
    plan_id = _plan(c, mid, {**FAST, "backups": 0, "evaluate": 3, "seed": 4})
    r = _wait(c, plan_id, 600.0)
    plan = r.json()
    assert r.status_code == 200 and plan["status"] == "completed", plan
    assert plan["options"]["evaluate"] == 3 and plan["options"]["seed"] == 4
    for cand in plan["candidates"]:
        low, high = cand["success_ci95"]
        assert 0 <= low <= cand["success_rate"] <= high <= 1
        assert cand["targets_identified_mean"] is not None and cand["targets_identified_mean"] >= 0
        if cand["success_rate"] > 0:
            assert cand["sim_time_p90_s"] > 0
    # The pre-selected one follows the evaluation's rule (weed_core.planner.evaluate.choose).
    assert plan["chosen"] == choose(plan["candidates"])


def test_deleting_the_mission_deletes_its_plans(c: httpx.Client) -> None:
    mid, _ = _create(c, survey_mission())
    done = _plan(c, mid, FAST)
    assert _wait(c, done).json()["status"] == "completed"
    running = _plan(c, mid, {**FAST, "evaluate": 200})
    assert c.delete(f"/api/missions/{mid}").status_code == 200
    for plan_id in (done, running):
        assert c.get(f"/api/plans/{plan_id}").status_code == 404
    # Its job was cancelled with it: both slots are free again within seconds.
    other, _ = _create(c, survey_mission())
    long = {**FAST, "evaluate": 200}
    first = poll(
        lambda: c.post(f"/api/missions/{other}/plans", json=long),
        lambda r: r.status_code == 202,
        "the deleted mission's plan did not stop",
        30.0,
        0.5,
    )
    second = poll(
        lambda: c.post(f"/api/missions/{other}/plans", json=long),
        lambda r: r.status_code == 202,
        "the deleted mission's plan did not free its slot",
        30.0,
        0.5,
    )
    for r in (first, second):
        c.post(f"/api/plans/{r.json()['id']}/cancel")
        assert _wait(c, r.json()["id"], 60.0).json()["status"] == "cancelled"
