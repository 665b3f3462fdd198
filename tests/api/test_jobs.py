"""The run machinery over HTTP with a paced job: queue, progress stream, cancel, restart."""

from __future__ import annotations

import json
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
from api_samples import create, small_mission
from api_server import Server, serving, start_server
from api_wait import wait_run

HERE = Path(__file__).resolve().parent
ENV = {
    "WEED_JOB_TASK": "api_tasks:paced",
    "WEED_QUEUE_SIZE": "3",
    "WEED_WORKERS": "1",
    "WEED_LOAD_EXAMPLES": "false",
    "PYTHONPATH": str(HERE),
}


@pytest.fixture(scope="module")
def paced_server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    yield from serving(tmp_path_factory.mktemp("jobs") / "data", ENV)


def _mission(c: httpx.Client, wall_s: float, name: str = "paced") -> str:
    m = small_mission(name)
    m["settings"]["time_budget_s"] = wall_s * 1000.0
    return create(c, m)


def test_a_run_completes_in_a_worker_process(paced_server: Server) -> None:
    with paced_server.client() as c:
        mid = _mission(c, 0.4)
        r = c.post(f"/api/missions/{mid}/runs", json={"seed": 7})
        assert r.status_code == 202
        assert r.json()["status"] == "queued"
        run = wait_run(c, r.json()["id"], {"completed", "failed"})
        assert run["status"] == "completed", run
        assert run["seed"] == 7 and run["mission_id"] == mid and run["mission_revision"] == 1
        assert run["progress"] == 1.0
        assert run["summary"]["worker_pid"] != paced_server.proc.pid
        assert run["finished_at"] and run["created_at"] <= run["finished_at"]
        history = c.get(f"/api/missions/{mid}/runs").json()
        assert [h["id"] for h in history] == [run["id"]]


def test_a_run_without_a_seed_gets_one(paced_server: Server) -> None:
    with paced_server.client() as c:
        mid = _mission(c, 0.05)
        r = c.post(f"/api/missions/{mid}/runs")
        assert r.status_code == 202
        run = wait_run(c, r.json()["id"], {"completed"})
        assert isinstance(run["seed"], int)


def test_progress_streams_as_server_sent_events_until_the_end(paced_server: Server) -> None:
    with paced_server.client() as c:
        mid = _mission(c, 1.5)
        run_id = c.post(f"/api/missions/{mid}/runs").json()["id"]
        events: list[tuple[str, dict[str, Any]]] = []
        with c.stream("GET", f"/api/runs/{run_id}/stream") as r:
            assert r.headers["content-type"].startswith("text/event-stream")
            kind = ""
            for line in r.iter_lines():
                if line.startswith("event: "):
                    kind = line[7:]
                elif line.startswith("data: "):
                    events.append((kind, json.loads(line[6:])))
    progress = [e["progress"] for k, e in events if k == "progress"]
    assert len(progress) >= 3, events
    assert progress == sorted(progress)
    assert any(0 < p < 1 for p in progress), progress
    assert {e["status"] for k, e in events if k == "progress"} >= {"running", "completed"}
    assert events[-1][0] == "end"
    assert events[-1][1]["status"] == "completed"
    assert events[-1][1]["progress"] == 1.0


def test_stream_of_a_finished_run_ends_at_once(paced_server: Server) -> None:
    with paced_server.client() as c:
        mid = _mission(c, 0.05)
        run_id = c.post(f"/api/missions/{mid}/runs").json()["id"]
        wait_run(c, run_id, {"completed"})
        r = c.get(f"/api/runs/{run_id}/stream")
        assert "event: end" in r.text
        assert '"completed"' in r.text


def test_a_failing_job_is_failed_with_its_error(paced_server: Server) -> None:
    with paced_server.client() as c:
        mid = _mission(c, 0.05, name="explode")
        run_id = c.post(f"/api/missions/{mid}/runs").json()["id"]
        run = wait_run(c, run_id, {"completed", "failed"})
        assert run["status"] == "failed"
        assert "on purpose" in run["error"]
        assert c.get("/api/health").json()["status"] == "ok"


def test_cancel_stops_a_running_and_a_queued_run(paced_server: Server) -> None:
    with paced_server.client() as c:
        mid = _mission(c, 60)
        first = c.post(f"/api/missions/{mid}/runs").json()["id"]
        second = c.post(f"/api/missions/{mid}/runs").json()["id"]
        wait_run(c, first, {"running"})
        health = c.get("/api/health").json()
        assert health["runs_running"] == 1 and health["queue"] == 1
        assert c.post(f"/api/runs/{second}/cancel").status_code == 200
        assert c.post(f"/api/runs/{first}/cancel").status_code == 200
        t0 = time.monotonic()
        assert wait_run(c, first, {"cancelled", "completed"}, timeout_s=10)["status"] == "cancelled"
        assert (
            wait_run(c, second, {"cancelled", "completed"}, timeout_s=10)["status"] == "cancelled"
        )
        assert time.monotonic() - t0 < 5
        again = c.post(f"/api/runs/{first}/cancel")
        assert again.status_code == 409
        assert "cancelled" in again.json()["detail"]["message"]


def test_a_full_queue_answers_503_and_frees_up(paced_server: Server) -> None:
    with paced_server.client() as c:
        mid = _mission(c, 60)
        ids = [c.post(f"/api/missions/{mid}/runs").json()["id"] for _ in range(3)]
        full = c.post(f"/api/missions/{mid}/runs")
        assert full.status_code == 503
        assert "full" in full.json()["detail"]["message"]
        assert full.headers["retry-after"]
        for run_id in ids:
            c.post(f"/api/runs/{run_id}/cancel")
        for run_id in ids:
            wait_run(c, run_id, {"cancelled"})
        short = _mission(c, 0.05)
        assert c.post(f"/api/missions/{short}/runs").status_code == 202


def test_health_answers_while_the_workers_are_busy(paced_server: Server) -> None:
    with paced_server.client() as c:
        mid = _mission(c, 60)
        run_id = c.post(f"/api/missions/{mid}/runs").json()["id"]
        wait_run(c, run_id, {"running"})
        t0 = time.monotonic()
        for _ in range(20):
            assert c.get("/api/health").status_code == 200
        assert time.monotonic() - t0 < 5
        c.post(f"/api/runs/{run_id}/cancel")
        wait_run(c, run_id, {"cancelled"})


def _start_two(c: httpx.Client) -> tuple[str, str]:
    """A running and a queued run (one worker) that would take two minutes each."""
    mid = _mission(c, 120)
    running = c.post(f"/api/missions/{mid}/runs").json()["id"]
    queued = c.post(f"/api/missions/{mid}/runs").json()["id"]
    wait_run(c, running, {"running"})
    return running, queued


def _assert_interrupted(c: httpx.Client, run_ids: tuple[str, str]) -> None:
    for run_id in run_ids:
        run = c.get(f"/api/runs/{run_id}").json()
        assert run["status"] == "interrupted", run
        assert run["finished_at"]
        assert "stopped" in run["error"]
    assert c.get("/api/health").json()["runs_running"] == 0


@pytest.mark.slow
def test_a_restart_marks_unfinished_runs_interrupted(tmp_path: Path) -> None:
    """First a clean stop (SIGTERM), then a crash (SIGKILL): neither leaves a run 'running'."""
    data = tmp_path / "data"
    srv = start_server(data, ENV)
    try:
        with srv.client() as c:
            stopped = _start_two(c)
    finally:
        srv.stop()
    srv = start_server(data, ENV)
    try:
        with srv.client() as c:
            _assert_interrupted(c, stopped)
            crashed = _start_two(c)
    finally:
        srv.stop(kill=True)
    half_upload = data / "tmp" / "cut-short.part"  # what a crash mid-upload leaves
    half_upload.parent.mkdir(exist_ok=True)
    half_upload.write_bytes(b"\x89MCAP")
    srv = start_server(data, ENV)
    try:
        assert not half_upload.exists()
        with srv.client() as c:
            _assert_interrupted(c, crashed)
            _assert_interrupted(c, stopped)
    finally:
        srv.stop()


def test_a_stop_does_not_wait_for_open_progress_streams(tmp_path: Path) -> None:
    import threading

    srv = start_server(tmp_path / "data", ENV)
    try:
        with srv.client() as c:
            mid = _mission(c, 120)
            run_id = c.post(f"/api/missions/{mid}/runs").json()["id"]
            wait_run(c, run_id, {"running"})

        def follow() -> None:
            try:
                with srv.client() as c, c.stream("GET", f"/api/runs/{run_id}/stream") as r:
                    for _ in r.iter_lines():
                        pass
            except httpx.HTTPError:
                pass  # the stop cuts the stream: the browser falls back to polling

        watcher = threading.Thread(target=follow, daemon=True)
        watcher.start()
        time.sleep(0.5)
        t0 = time.monotonic()
        srv.proc.terminate()
        srv.proc.wait(timeout=30)
        assert time.monotonic() - t0 < 15
    finally:
        srv.stop(kill=True)
