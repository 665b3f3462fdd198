"""Deleting a campaign and reading its rows incrementally, over HTTP on a real server."""

from __future__ import annotations

from typing import Any

import httpx
import pytest
from api_samples import create
from api_wait import ACTIVE, get_json, poll, wait_campaign
from campaign_samples import CAMPAIGN_ENV, open_mission, start_campaign


@pytest.fixture(scope="module")
def campaign_env() -> dict[str, str]:
    """Two campaigns at once: one is kept while another runs (campaign_server in conftest)."""
    return {**CAMPAIGN_ENV, "WEED_CAMPAIGNS_AT_ONCE": "2"}


def test_a_running_campaign_is_409_until_cancelled_then_deleted_with_its_rows(
    campaign_client: httpx.Client,
) -> None:
    mid = create(campaign_client, open_mission("delete me", length_m=30))
    keep = start_campaign(campaign_client, mid, 2, seed=5)
    wait_campaign(campaign_client, keep)
    ident = start_campaign(campaign_client, mid, 300)
    # Rows are stored in batches, a little after they count as done: wait until two are stored.
    stored = poll(
        lambda: get_json(campaign_client, f"/api/campaigns/{ident}/runs"),
        lambda rows: len(rows) >= 2,
        f"campaign {ident} stored no 2 rows",
        120.0,
    )
    refused = campaign_client.delete(f"/api/campaigns/{ident}")
    assert refused.status_code == 409
    assert "cancel it first" in refused.json()["detail"]["message"]
    assert campaign_client.get(f"/api/campaigns/{ident}").json()["status"] == "running"
    rows = campaign_client.get(f"/api/campaigns/{ident}/runs").json()
    assert len(rows) >= len(stored)  # the refused delete lost nothing
    campaign_client.post(f"/api/campaigns/{ident}/cancel")
    assert wait_campaign(campaign_client, ident, timeout_s=10)["status"] == "cancelled"
    gone = campaign_client.delete(f"/api/campaigns/{ident}")
    assert gone.status_code == 204 and gone.content == b""
    for path in (f"/api/campaigns/{ident}", f"/api/campaigns/{ident}/runs"):
        r = campaign_client.get(path)
        assert r.status_code == 404 and ident in r.json()["detail"]["message"], path
    assert campaign_client.get(f"/api/campaigns/{ident}/failures").status_code == 404
    assert [x["id"] for x in campaign_client.get(f"/api/missions/{mid}/campaigns").json()] == [keep]
    # The other campaign of the mission keeps its rows; deleting twice is a 404.
    assert len(campaign_client.get(f"/api/campaigns/{keep}/runs").json()) == 2
    assert campaign_client.delete(f"/api/campaigns/{ident}").status_code == 404
    assert campaign_client.delete(f"/api/campaigns/{keep}").status_code == 204
    assert campaign_client.get(f"/api/missions/{mid}/campaigns").json() == []


def test_rows_after_a_seq_are_those_stored_since_and_add_up_to_all(
    campaign_client: httpx.Client,
) -> None:
    mid = create(campaign_client, open_mission("incremental", length_m=10))
    ident = start_campaign(campaign_client, mid, 24, seed=3)
    seen: dict[int, dict[str, Any]] = {}
    last, polls = 0, 0
    while True:
        camp = campaign_client.get(f"/api/campaigns/{ident}").json()
        new = campaign_client.get(f"/api/campaigns/{ident}/runs", params={"after": last}).json()
        polls += 1
        assert all(r["seq"] > last for r in new)
        assert [r["seq"] for r in new] == sorted(r["seq"] for r in new)
        for r in new:
            assert r["index"] not in seen, "a row came twice"
            seen[r["index"]] = r
        last = max([last, *(r["seq"] for r in new)])
        if camp["status"] not in ACTIVE and camp["progress"]["done"] == len(seen):
            break
    whole = campaign_client.get(f"/api/campaigns/{ident}/runs").json()
    assert [r["index"] for r in whole] == list(range(24))
    assert [seen[r["index"]] for r in whole] == whole
    assert campaign_client.get(f"/api/campaigns/{ident}/runs", params={"after": last}).json() == []
    assert polls >= 2
    bad = campaign_client.get(f"/api/campaigns/{ident}/runs", params={"after": -1})
    assert bad.status_code == 422
    text = campaign_client.get(f"/api/campaigns/{ident}/runs", params={"after": "x"})
    assert text.status_code == 422 and "after" in text.text


def test_openapi_declares_the_delete_and_the_after_parameter(campaign_client: httpx.Client) -> None:
    spec = campaign_client.get("/openapi.json").json()
    delete = spec["paths"]["/api/campaigns/{campaign_id}"]["delete"]["responses"]
    assert {"204", "404", "409"} <= set(delete)
    error = {"$ref": "#/components/schemas/ErrorBody"}
    assert delete["409"]["content"]["application/json"]["schema"] == error
    params = spec["paths"]["/api/campaigns/{campaign_id}/runs"]["get"]["parameters"]
    assert "after" in {p["name"] for p in params}
    assert "seq" in spec["components"]["schemas"]["CampaignRunOut"]["properties"]
