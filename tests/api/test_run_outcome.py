"""A run's job and its mission's outcome are two things, and every answer about a run says both.

QE3 is the reproduction: the robot drives off the bank the sonar cannot see and is disabled.
The simulation runs to its end (the job completed), the mission failed.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import httpx
import pytest
from api_server import Server
from api_wait import start_run, wait_run

QE3 = Path(__file__).resolve().parents[2] / "missions" / "mod-qe3-village.mission.json"


@pytest.fixture(scope="module")
def qe3_run(server: Server) -> dict[str, Any]:
    """QE3 simulated once with seed 1 (the robot ends disabled on the bank)."""
    with server.client() as c:
        mid = c.post("/api/missions", json=json.loads(QE3.read_text())).json()["id"]
        return wait_run(c, start_run(c, mid, seed=1), timeout_s=120)


def test_a_disabled_robot_is_a_failed_mission_not_a_completed_run(qe3_run: dict[str, Any]) -> None:
    assert qe3_run["summary"]["status"] == "failed", qe3_run["summary"]
    assert qe3_run["summary"]["reason"] == "disabled"
    assert qe3_run["status"] == "completed"  # the job: the simulation ran to its end
    assert qe3_run["outcome"] == "failed/disabled"  # the mission
    # Progress says how far the mission got, not that the job is over.
    assert qe3_run["progress"] < 1.0


def test_the_run_list_and_the_stream_carry_the_same_outcome(
    client: httpx.Client, qe3_run: dict[str, Any]
) -> None:
    runs = client.get(f"/api/missions/{qe3_run['mission_id']}/runs").json()
    mine = next(r for r in runs if r["id"] == qe3_run["id"])
    assert mine["outcome"] == "failed/disabled"
    text = client.get(f"/api/runs/{qe3_run['id']}/stream").text
    end = re.search(r"event: end\ndata: (.*)\n", text)
    assert end is not None, text
    assert json.loads(end.group(1))["outcome"] == "failed/disabled"


def test_the_downloaded_3d_replay_is_titled_with_the_outcome(
    client: httpx.Client, qe3_run: dict[str, Any]
) -> None:
    r = client.get(f"/api/runs/{qe3_run['id']}/replay.html", timeout=120)
    assert r.status_code == 200, r.text[:300]
    title = re.search(r"<title>(.*?)</title>", r.text)
    assert title is not None
    assert "failed: disabled" in title.group(1) and "completed" not in title.group(1)


def test_a_completed_mission_has_the_completed_outcome(client: httpx.Client) -> None:
    from api_samples import small_mission

    m = small_mission("outcome ok", n=2, step_deg=0.0001)
    m["settings"] = {"perfect_sensing": True}
    mid = client.post("/api/missions", json=m).json()["id"]
    run = wait_run(client, start_run(client, mid, seed=2), timeout_s=60)
    assert run["status"] == "completed" and run["outcome"] == "completed", run
    assert run["progress"] == 1.0


def test_the_live_3d_replay_names_the_run_with_its_outcome(
    client: httpx.Client, qe3_run: dict[str, Any], tmp_path: Path
) -> None:
    from app.replay.model import prepare_run
    from weed_core.runlog import read_run

    log = tmp_path / "qe3.mcap"
    log.write_bytes(client.get(f"/api/runs/{qe3_run['id']}/log.mcap").content)
    run = prepare_run(qe3_run["id"], read_run(log))
    assert run.title == "MOD qualifying 3: village survey · failed: disabled"
    assert run.outcome == "failed: disabled"  # heads the replay's panel
