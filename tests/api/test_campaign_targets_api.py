"""Random targets over HTTP: ``world.random_targets`` in a campaign, its summary keys, bad specs."""

from __future__ import annotations

from typing import Any

import httpx
import pytest
from api_samples import create
from api_server import Server
from api_wait import wait_campaign
from campaign_samples import CAMPAIGN_ENV, ll, open_mission


@pytest.fixture(scope="module")
def campaign_env() -> dict[str, str]:
    """One campaign at once: these tests start two."""
    return {**CAMPAIGN_ENV, "WEED_CAMPAIGNS_AT_ONCE": "1"}


def _surveyed() -> dict[str, Any]:
    """A 60 m drive along a strip where persons are likely: most are identified (48 m range)."""
    m = open_mission("random targets", length_m=60.0)
    strip = [ll(0, -25), ll(60, -25), ll(60, 25), ll(0, 25)]
    m["interest_areas"] = [{"id": "strip", "points": strip, "value": 2}]
    m["survey"] = {"target_class": "person"}
    m["geofence"] = {"points": [ll(-40, -40), ll(100, -40), ll(100, 40), ll(-40, 40)]}
    return m


@pytest.mark.slow  # four simulated 60 m drives: about 11 s on the shared machine
def test_a_campaign_with_random_targets_reports_how_many_were_identified(
    campaign_server: Server,
) -> None:
    with campaign_server.client() as c:
        mid = create(c, _surveyed())
        body = {"runs": 4, "seed": 3, "vary": ["world.random_targets=4"]}
        r = c.post(f"/api/missions/{mid}/campaigns", json=body)
        assert r.status_code == 202, r.text
        camp = wait_campaign(c, r.json()["id"])
        assert camp["status"] == "completed"
        s = camp["summary"]
        assert s["targets_drawn_mean"] == 4
        assert 0 < s["targets_identified_mean"] <= 4
        assert 0 <= s["targets_identified_p10"] <= s["targets_identified_mean"]
        rows = c.get(f"/api/campaigns/{camp['id']}/runs").json()
        found = [row["random_identified"] for row in rows]
        assert s["targets_identified_mean"] == pytest.approx(sum(found) / 4)
        assert all(len(row["targets_identified"]) >= row["random_identified"] for row in rows)


def test_a_bad_random_target_count_is_a_422_naming_the_item(
    campaign_client: httpx.Client,
) -> None:
    mid = create(campaign_client, _surveyed())
    for spec, needle in [
        ("world.random_targets=2.5", "whole count"),
        ("world.random_targets=1e6", "between 0 and 1000"),
    ]:
        r = campaign_client.post(f"/api/missions/{mid}/campaigns", json={"runs": 2, "vary": [spec]})
        assert r.status_code == 422, r.text
        problems = r.json()["detail"]["problems"]
        assert any(p["item"] == "vary[0]" and needle in p["message"] for p in problems), problems
