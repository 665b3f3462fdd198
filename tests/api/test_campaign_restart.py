"""Campaigns across a server restart, and "replay this run" as an ordinary run with its log."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import httpx
import pytest
from api_samples import create
from api_server import start_server
from api_wait import get_json, poll, wait_campaign, wait_run
from campaign_samples import CAMPAIGN_ENV, open_mission, start_campaign, walled_mission
from mcap.reader import make_reader


def _stored_rows(c: httpx.Client, ident: str, at_least: int, timeout_s: float = 90) -> int:
    """Wait until the campaign has stored ``at_least`` rows; how many it has then."""
    rows = poll(
        lambda: get_json(c, f"/api/campaigns/{ident}/runs"),
        lambda rows: len(rows) >= at_least,
        f"campaign {ident} did not store {at_least} rows",
        timeout_s,
    )
    return len(rows)


@pytest.mark.slow
@pytest.mark.parametrize("kill", [True, False], ids=["killed", "stopped"])
def test_a_restart_marks_the_campaign_interrupted_and_keeps_its_rows(
    tmp_path: Path, kill: bool
) -> None:
    data = tmp_path / "data"
    first = start_server(data, CAMPAIGN_ENV)
    try:
        with first.client() as c:
            mid = create(c, open_mission("restart", length_m=30))
            ident = start_campaign(c, mid, 400)
            stored = _stored_rows(c, ident, 3)
    finally:
        first.stop(kill=kill)
    second = start_server(data, CAMPAIGN_ENV)
    try:
        with second.client() as c:
            camp = c.get(f"/api/campaigns/{ident}").json()
            assert camp["status"] == "interrupted"
            assert "stopped before the campaign finished" in camp["error"]
            rows = c.get(f"/api/campaigns/{ident}/runs").json()
            assert len(rows) >= stored
            assert len(rows) < 400
            assert camp["progress"]["done"] == len(rows)
            assert len({r["index"] for r in rows}) == len(rows)
            # Its summary is made from the rows it kept.
            assert camp["summary"]["runs"] == len(rows)
            assert camp["summary"]["success_rate"] == 1.0
            assert c.post(f"/api/campaigns/{ident}/cancel").status_code == 409
            # And the service takes new campaigns again.
            again = start_campaign(c, mid, 2)
            assert wait_campaign(c, again)["status"] == "completed"
    finally:
        second.stop()


def test_replaying_a_campaign_run_gives_the_same_run_with_its_mcap_log(tmp_path: Path) -> None:
    srv = start_server(tmp_path / "data", CAMPAIGN_ENV)
    try:
        with srv.client() as c:
            # A random unknown obstacle per run: the replay must rebuild run i's world too.
            mid = create(c, walled_mission("replay"))
            vary = ["robot.gps.sigma_m=0.5:2", "world.unknown_obstacles=0,2"]
            ident = start_campaign(c, mid, 4, seed=11, vary=vary)
            wait_campaign(c, ident)
            row = c.get(f"/api/campaigns/{ident}/runs").json()[2]
            # a count reads as a whole number in JSON (2, not 2.0), a measure as a float
            assert type(row["params"]["world.unknown_obstacles"]) is int, row["params"]
            assert type(row["params"]["robot.gps.sigma_m"]) is float, row["params"]
            r = c.post(f"/api/campaigns/{ident}/runs/2/replay")
            assert r.status_code == 202, r.text
            made = r.json()
            assert (made["seed"], made["index"], made["campaign_id"]) == (13, 2, ident)
            run = wait_run(c, made["id"], timeout_s=90)
            assert run["status"] == "completed", run
            assert run["mission_id"] == mid and run["seed"] == 13
            s = run["summary"]
            assert (s["status"], s["reason"]) == (row["status"], row["reason"])
            assert s["sim_time_s"] == pytest.approx(row["sim_time_s"], abs=1e-6)
            assert s["distance_m"] == pytest.approx(row["distance_m"], abs=1e-6)
            # It is listed with the mission's runs, and its log reads back with the mcap library.
            assert made["id"] in [x["id"] for x in c.get(f"/api/missions/{mid}/runs").json()]
            log = c.get(f"/api/runs/{made['id']}/log.mcap")
            assert log.status_code == 200
            path = tmp_path / "replay.mcap"
            path.write_bytes(log.content)
            with path.open("rb") as f:
                topics = Counter(ch.topic for _, ch, _ in make_reader(f).iter_messages())
            assert topics and max(topics.values()) > 10
            # Out of range and unknown campaigns are 404s.
            assert c.post(f"/api/campaigns/{ident}/runs/4/replay").status_code == 404
            assert c.post("/api/campaigns/nope/runs/0/replay").status_code == 404
    finally:
        srv.stop()
