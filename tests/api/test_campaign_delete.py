"""Deleting a campaign and reading its rows incrementally, over HTTP on a real server."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import httpx
import pytest
from api_server import Server, start_server
from campaign_samples import create, open_mission, wait_campaign, wait_done

ENV = {
    "WEED_LOAD_EXAMPLES": "false",
    "WEED_WORKERS": "1",
    "WEED_CAMPAIGN_WORKERS": "2",
    "WEED_CAMPAIGNS_AT_ONCE": "2",
}
FINAL = {"completed", "cancelled", "interrupted", "failed"}


@pytest.fixture(scope="module")
def srv(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    server = start_server(tmp_path_factory.mktemp("campaign-delete") / "data", ENV)
    yield server
    server.stop()


@pytest.fixture
def c(srv: Server) -> Iterator[httpx.Client]:
    with srv.client() as client:
        yield client


def _start(c: httpx.Client, mid: str, runs: int, seed: int = 0) -> str:
    r = c.post(f"/api/missions/{mid}/campaigns", json={"runs": runs, "seed": seed})
    assert r.status_code == 202, r.text
    ident: str = r.json()["id"]
    return ident


def test_a_running_campaign_is_409_until_cancelled_then_deleted_with_its_rows(
    c: httpx.Client,
) -> None:
    mid = create(c, open_mission("delete me", length_m=30))
    keep = _start(c, mid, 2, seed=5)
    wait_campaign(c, keep, FINAL)
    ident = _start(c, mid, 300)
    wait_done(c, ident, 2)
    refused = c.delete(f"/api/campaigns/{ident}")
    assert refused.status_code == 409
    assert "cancel it first" in refused.json()["detail"]["message"]
    assert c.get(f"/api/campaigns/{ident}").json()["status"] == "running"
    assert len(c.get(f"/api/campaigns/{ident}/runs").json()) >= 1  # nothing was lost
    c.post(f"/api/campaigns/{ident}/cancel")
    assert wait_campaign(c, ident, FINAL, timeout_s=10)["status"] == "cancelled"
    gone = c.delete(f"/api/campaigns/{ident}")
    assert gone.status_code == 204 and gone.content == b""
    for path in (f"/api/campaigns/{ident}", f"/api/campaigns/{ident}/runs"):
        r = c.get(path)
        assert r.status_code == 404 and ident in r.json()["detail"]["message"], path
    assert c.get(f"/api/campaigns/{ident}/failures").status_code == 404
    assert [x["id"] for x in c.get(f"/api/missions/{mid}/campaigns").json()] == [keep]
    # The other campaign of the mission keeps its rows; deleting twice is a 404.
    assert len(c.get(f"/api/campaigns/{keep}/runs").json()) == 2
    assert c.delete(f"/api/campaigns/{ident}").status_code == 404
    assert c.delete(f"/api/campaigns/{keep}").status_code == 204
    assert c.get(f"/api/missions/{mid}/campaigns").json() == []


def test_rows_after_a_seq_are_those_stored_since_and_add_up_to_all(c: httpx.Client) -> None:
    mid = create(c, open_mission("incremental", length_m=10))
    ident = _start(c, mid, 24, seed=3)
    seen: dict[int, dict[str, Any]] = {}
    last, polls = 0, 0
    while True:
        camp = c.get(f"/api/campaigns/{ident}").json()
        new = c.get(f"/api/campaigns/{ident}/runs", params={"after": last}).json()
        polls += 1
        assert all(r["seq"] > last for r in new)
        assert [r["seq"] for r in new] == sorted(r["seq"] for r in new)
        for r in new:
            assert r["index"] not in seen, "a row came twice"
            seen[r["index"]] = r
        last = max([last, *(r["seq"] for r in new)])
        if camp["status"] in FINAL and camp["progress"]["done"] == len(seen):
            break
    whole = c.get(f"/api/campaigns/{ident}/runs").json()
    assert [r["index"] for r in whole] == list(range(24))
    assert [seen[r["index"]] for r in whole] == whole
    assert c.get(f"/api/campaigns/{ident}/runs", params={"after": last}).json() == []
    assert polls >= 2
    bad = c.get(f"/api/campaigns/{ident}/runs", params={"after": -1})
    assert bad.status_code == 422
    text = c.get(f"/api/campaigns/{ident}/runs", params={"after": "x"})
    assert text.status_code == 422 and "after" in text.text


def test_openapi_declares_the_delete_and_the_after_parameter(c: httpx.Client) -> None:
    spec = c.get("/openapi.json").json()
    delete = spec["paths"]["/api/campaigns/{campaign_id}"]["delete"]["responses"]
    assert {"204", "404", "409"} <= set(delete)
    error = {"$ref": "#/components/schemas/ErrorBody"}
    assert delete["409"]["content"]["application/json"]["schema"] == error
    params = spec["paths"]["/api/campaigns/{campaign_id}/runs"]["get"]["parameters"]
    assert "after" in {p["name"] for p in params}
    assert "seq" in spec["components"]["schemas"]["CampaignRunOut"]["properties"]
