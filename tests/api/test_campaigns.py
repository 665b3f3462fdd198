"""Campaigns over HTTP on a real server: start, progress, rows, CSV, failures, cancel, limits."""

from __future__ import annotations

import csv
import io
from typing import Any

import httpx
import pytest
from api_samples import create
from api_server import Server
from api_wait import get_json, poll, wait_campaign, wait_campaign_runs
from campaign_samples import (
    CAMPAIGN_ENV,
    FRAME,
    WALL_X_M,
    open_mission,
    start_campaign,
    walled_mission,
)


@pytest.fixture(scope="module")
def campaign_env() -> dict[str, str]:
    """One campaign at once and at most 400 runs, the limits these tests reach."""
    return {**CAMPAIGN_ENV, "WEED_CAMPAIGN_MAX_RUNS": "400", "WEED_CAMPAIGNS_AT_ONCE": "1"}


@pytest.fixture(scope="module")
def open_done(campaign_server: Server) -> dict[str, Any]:
    """A finished 8-run campaign on open ground with one varied key."""
    with campaign_server.client() as c:
        mid = create(c, open_mission())
        body = {"runs": 8, "seed": 40, "vary": ["robot.gps.sigma_m=0.2:1.0"]}
        r = c.post(f"/api/missions/{mid}/campaigns", json=body)
        assert r.status_code == 202, r.text
        assert r.json()["status"] == "queued"
        return wait_campaign(c, r.json()["id"])


def test_open_ground_campaign_completes_every_run(open_done: dict[str, Any]) -> None:
    camp = open_done
    assert camp["status"] == "completed"
    assert camp["progress"]["done"] == camp["progress"]["runs"] == 8
    assert camp["progress"]["success_rate"] == 1.0
    s = camp["summary"]
    assert s["runs"] == 8 and s["success_rate"] == 1.0
    low, high = s["success_ci95"]
    assert 0.6 < low < 1.0 and high == pytest.approx(1.0)
    assert s["outcomes"] == {"completed": 8}
    assert s["engine"] == "local"
    assert s["sim_time_s"]["p10"] <= s["sim_time_s"]["p50"] <= s["sim_time_s"]["p90"]
    assert set(s["sensitivity"]) == {"robot.gps.sigma_m"}
    assert camp["vary"] == ["robot.gps.sigma_m=0.2:1.0"]


def test_rows_have_seed_s_plus_i_and_the_varied_value(
    campaign_client: httpx.Client, open_done: Any
) -> None:
    rows = campaign_client.get(f"/api/campaigns/{open_done['id']}/runs").json()
    assert [r["index"] for r in rows] == list(range(8))
    assert [r["seed"] for r in rows] == [40 + i for i in range(8)]
    sigmas = [r["params"]["robot.gps.sigma_m"] for r in rows]
    assert all(0.2 <= v <= 1.0 for v in sigmas)
    assert len(set(sigmas)) == 8  # drawn per run, not one value for all
    assert all(r["status"] == "completed" and r["distance_m"] > 5 for r in rows)


def test_runs_csv_has_one_row_per_run_and_a_column_per_varied_key(
    campaign_client: httpx.Client, open_done: Any
) -> None:
    r = campaign_client.get(f"/api/campaigns/{open_done['id']}/runs", params={"format": "csv"})
    assert r.status_code == 200
    assert r.headers["content-type"].startswith("text/csv")
    table = list(csv.DictReader(io.StringIO(r.text)))
    assert len(table) == 8
    for col in ("seed", "status", "reason", "sim_time_s", "distance_m", "route_switches"):
        assert col in table[0]
    assert [int(t["seed"]) for t in table] == [40 + i for i in range(8)]
    rows = campaign_client.get(f"/api/campaigns/{open_done['id']}/runs").json()
    assert [float(t["robot.gps.sigma_m"]) for t in table] == pytest.approx(
        [row["params"]["robot.gps.sigma_m"] for row in rows]
    )


def test_mission_lists_its_campaigns(campaign_client: httpx.Client, open_done: Any) -> None:
    listed = campaign_client.get(f"/api/missions/{open_done['mission_id']}/campaigns").json()
    assert [x["id"] for x in listed] == [open_done["id"]]
    assert listed[0]["summary"]["success_rate"] == 1.0
    assert campaign_client.get("/api/missions/nope/campaigns").status_code == 404


def test_walled_route_fails_blocked_and_the_failures_sit_at_the_wall(
    campaign_client: httpx.Client,
) -> None:
    mid = create(campaign_client, walled_mission())
    camp = wait_campaign(campaign_client, start_campaign(campaign_client, mid, 4, seed=3))
    assert camp["summary"]["success_rate"] == 0.0
    assert camp["summary"]["outcomes"] == {"failed/blocked": 4}
    geo = campaign_client.get(f"/api/campaigns/{camp['id']}/failures").json()
    assert geo["type"] == "FeatureCollection" and geo["unlocated"] == 0
    assert len(geo["features"]) == 4
    for f in geo["features"]:
        assert f["properties"]["role"] == "failure"
        assert f["properties"]["reason"] == "blocked"
        lon, lat = f["geometry"]["coordinates"]
        x, y = FRAME.to_local(lat, lon)
        # The robot stopped short of the wall, on its route: not at the start, not past it.
        assert WALL_X_M - 6 < x < WALL_X_M and abs(y) < 3, (x, y)


def test_cancel_stops_the_campaign_and_keeps_its_finished_runs(
    campaign_client: httpx.Client,
) -> None:
    mid = create(campaign_client, open_mission("cancel me", length_m=30))
    ident = start_campaign(campaign_client, mid, 300)
    wait_campaign_runs(campaign_client, ident, 2)
    # While it runs, the summary covers the runs so far.
    live = poll(
        lambda: get_json(campaign_client, f"/api/campaigns/{ident}"),
        lambda camp: camp["summary"] is not None,
        f"campaign {ident} had no summary while running",
        timeout_s=20,
    )
    assert live["status"] == "running"
    assert 1 <= live["summary"]["runs"] < 300 and live["summary"]["runs_planned"] == 300
    assert live["summary"]["success_rate"] == 1.0
    # One campaign at once on this server: a second is refused while this one runs.
    second = campaign_client.post(f"/api/missions/{mid}/campaigns", json={"runs": 2})
    assert second.status_code == 429
    assert "WEED_CAMPAIGNS_AT_ONCE" in second.json()["detail"]["message"]
    assert campaign_client.post(f"/api/campaigns/{ident}/cancel").json()["status"] == "cancelling"
    camp = wait_campaign(campaign_client, ident, timeout_s=10)
    assert camp["status"] == "cancelled"
    rows = campaign_client.get(f"/api/campaigns/{ident}/runs").json()
    assert 2 <= len(rows) < 300
    assert camp["progress"]["done"] == len(rows)
    assert camp["summary"]["runs"] == len(rows)
    again = campaign_client.post(f"/api/campaigns/{ident}/cancel")
    assert again.status_code == 409
    assert "cancelled" in again.json()["detail"]["message"]


def test_too_many_runs_is_a_422_naming_the_field_and_the_limit(
    campaign_client: httpx.Client,
) -> None:
    limits = campaign_client.get("/api/config").json()["limits"]
    assert (limits["campaign_max_runs"], limits["campaigns_at_once"]) == (400, 1)
    mid = create(campaign_client, open_mission("limits"))
    r = campaign_client.post(f"/api/missions/{mid}/campaigns", json={"runs": 401})
    assert r.status_code == 422
    detail = r.json()["detail"]
    assert "400" in detail["message"]
    assert detail["problems"][0]["field"] == "runs"
    assert campaign_client.get(f"/api/missions/{mid}/campaigns").json() == []


@pytest.mark.parametrize(
    ("vary", "needle"),
    [
        (["robot.no_such_thing=1:2"], "no_such_thing"),
        (["speed_profile"], "speed_profile"),
        (["robot.gps.sigma_m=3:x"], "robot.gps.sigma_m"),
    ],
)
def test_a_bad_variation_is_a_422_naming_the_item(
    campaign_client: httpx.Client, vary: list[str], needle: str
) -> None:
    mid = create(campaign_client, open_mission("bad vary"))
    r = campaign_client.post(
        f"/api/missions/{mid}/campaigns", json={"runs": 2, "vary": ["robot.gps.sigma_m=1", *vary]}
    )
    assert r.status_code == 422, r.text
    problems = r.json()["detail"]["problems"]
    items = {p["item"] for p in problems}
    assert "vary[1]" in items
    assert any(needle in p["message"] for p in problems if p["item"] == "vary[1]")
    assert "Traceback" not in r.text and "/work" not in r.text


def test_malformed_requests_are_4xx_never_500(campaign_client: httpx.Client) -> None:
    mid = create(campaign_client, open_mission("malformed"))
    url = f"/api/missions/{mid}/campaigns"
    bodies: list[dict[str, Any]] = [
        {"runs": 0},
        {"runs": "many"},
        {"runs": 2, "colour": "red"},
        {"runs": 2.5},
        {"runs": 2, "seed": -1},
        {"runs": 2, "vary": ["robot.gps.sigma_m=" + "1" * 600]},
        {"runs": 2, "vary": [f"robot.gps.sigma_m={i}" for i in range(17)]},
        {"runs": 2, "vary": "robot.gps.sigma_m=1"},
    ]
    for body in bodies:
        r = campaign_client.post(url, json=body)
        assert r.status_code == 422, (body, r.text)
    assert campaign_client.post("/api/missions/nope/campaigns", json={"runs": 2}).status_code == 404
    assert campaign_client.get("/api/campaigns/nope").status_code == 404
    assert campaign_client.get("/api/campaigns/nope/failures").status_code == 404
    assert (
        campaign_client.get("/api/campaigns/nope/runs", params={"format": "xml"}).status_code == 422
    )


def test_a_key_varied_twice_is_a_422(campaign_client: httpx.Client) -> None:
    mid = create(campaign_client, open_mission("twice"))
    body = {"runs": 2, "vary": ["robot.gps.sigma_m=1", "robot.gps.sigma_m=2"]}
    r = campaign_client.post(f"/api/missions/{mid}/campaigns", json=body)
    assert r.status_code == 422
    assert "more than once" in r.json()["detail"]["message"]
    assert r.json()["detail"]["problems"][0]["item"] == "vary"


def test_openapi_declares_the_campaign_responses(campaign_client: httpx.Client) -> None:
    spec = campaign_client.get("/openapi.json").json()
    paths = spec["paths"]
    get = paths["/api/campaigns/{campaign_id}"]["get"]["responses"]["200"]
    assert get["content"]["application/json"]["schema"]["$ref"].endswith("/CampaignOut")
    runs = paths["/api/campaigns/{campaign_id}/runs"]["get"]["responses"]["200"]["content"]
    assert "text/csv" in runs and "application/json" in runs
    post = paths["/api/missions/{mission_id}/campaigns"]["post"]["responses"]
    assert "202" in post
    fails = paths["/api/campaigns/{campaign_id}/failures"]["get"]["responses"]["200"]
    assert fails["content"]["application/json"]["schema"]["$ref"].endswith("/FailureCollection")
    assert "eta_s" in spec["components"]["schemas"]["CampaignProgress"]["properties"]
    error = {"$ref": "#/components/schemas/ErrorBody"}
    for path, method, codes in (
        ("/api/missions/{mission_id}/campaigns", "post", ("404", "422", "429", "503")),
        ("/api/campaigns/{campaign_id}/cancel", "post", ("404", "409")),
        ("/api/campaigns/{campaign_id}/runs/{index}/replay", "post", ("404", "409", "503")),
    ):
        declared = paths[path][method]["responses"]
        for code in codes:
            assert declared[code]["content"]["application/json"]["schema"] == error, (path, code)


def test_deleting_the_mission_stops_its_running_campaign(
    campaign_server: Server, campaign_client: httpx.Client
) -> None:
    mid = create(campaign_client, open_mission("deleted under it", length_m=30))
    ident = start_campaign(campaign_client, mid, 300)
    wait_campaign_runs(campaign_client, ident, 2)
    assert campaign_client.delete(f"/api/missions/{mid}").status_code == 200
    assert campaign_client.get(f"/api/campaigns/{ident}").status_code == 404
    # The campaign's slot frees up (one at once on this server) and nothing failed loudly.
    other = create(campaign_client, open_mission("after the delete"))
    r = poll(
        lambda: campaign_client.post(f"/api/missions/{other}/campaigns", json={"runs": 1}),
        lambda answer: answer.status_code != 429,
        "the deleted mission's campaign slot did not free up",
        timeout_s=20,
    )
    assert r.status_code == 202
    assert wait_campaign(campaign_client, r.json()["id"])["status"] == "completed"
    assert "Traceback" not in campaign_server.log()
