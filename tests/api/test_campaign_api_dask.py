"""Campaigns in the server on a Dask cluster (``WEED_DASK_SCHEDULER``): a real LocalCluster."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from api_samples import create
from api_server import start_server
from api_wait import wait_campaign
from campaign_samples import start_campaign, walled_mission

from weed_core.campaign import CampaignSpec, parse_vary, simulate_run
from weed_core.mission import Mission

ENV = {"WEED_LOAD_EXAMPLES": "false", "WEED_WORKERS": "1"}


@pytest.fixture(scope="module")
def cluster() -> Iterator[Any]:
    """A LocalCluster of two single-threaded worker processes on loopback."""
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as lc:
        yield lc


@pytest.mark.slow
def test_a_campaign_on_the_dask_cluster_equals_the_local_simulation(
    tmp_path: Path, cluster: Any
) -> None:
    srv = start_server(tmp_path / "data", {**ENV, "WEED_DASK_SCHEDULER": cluster.scheduler_address})
    try:
        with srv.client() as c:
            body_mission = walled_mission("on dask")
            mid = create(c, body_mission)
            vary = ["world.unknown_obstacles=0,2", "robot.gps.sigma_m=0.5:2"]
            camp = wait_campaign(c, start_campaign(c, mid, 4, seed=9, vary=vary))
            assert camp["status"] == "completed", camp
            assert camp["engine"] == "dask" and camp["summary"]["engine"] == "dask"
            rows = c.get(f"/api/campaigns/{camp['id']}/runs").json()
            stored = c.get(f"/api/missions/{mid}").json()["mission"]
    finally:
        srv.stop()
    # The same runs simulated here, without any engine: row for row the same.
    mission_json = Mission.model_validate(stored).model_dump_json()
    spec = CampaignSpec(runs=4, seed=9, vary=tuple(parse_vary(v) for v in vary))
    expected = [simulate_run(mission_json, spec, i).to_dict() for i in range(4)]
    # Each row also carries the order it was stored in (its seq), which the core knows nothing of.
    assert len({r.pop("seq") for r in rows}) == 4
    assert rows == json.loads(json.dumps(expected))  # as JSON carries them: exactly


@pytest.mark.slow
def test_an_unreachable_scheduler_fails_the_campaign_with_a_message(tmp_path: Path) -> None:
    srv = start_server(tmp_path / "data", {**ENV, "WEED_DASK_SCHEDULER": "tcp://127.0.0.1:9"})
    try:
        with srv.client() as c:
            mid = create(c, walled_mission("no cluster"))
            camp = wait_campaign(c, start_campaign(c, mid, 2), timeout_s=90)
            assert camp["status"] == "failed"
            assert "127.0.0.1:9" in camp["error"], camp["error"]
            assert c.get(f"/api/campaigns/{camp['id']}/runs").json() == []
            # The service itself is fine.
            assert c.get("/api/health").status_code == 200
    finally:
        srv.stop()
