"""Vehicle links through a real server, with our simulator as the MAVLink vehicle (loopback only).

A planner connects, sees the vehicle's heartbeat and telemetry, uploads a stored mission,
downloads it into a new mission, starts and pauses it; a viewer only watches (403 for every
action); the closed link's session is a run whose MCAP log replays.
"""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
from api_samples import create
from api_server import REPO, Server, start_server
from api_wait import poll

from weed_core.runlog import read_run

PLANNER = "planner-token-" + "x" * 24
VIEWER = "viewer-token-" + "y" * 24
MISSION = REPO / "missions" / "mod-qe1-road.mission.json"
pytestmark = pytest.mark.slow


def _bearer(token: str) -> dict[str, str]:
    return {"Authorization": f"Bearer {token}"}


def _free_udp() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture(scope="module")
def guarded(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    srv = start_server(
        tmp_path_factory.mktemp("links") / "data",
        env={"WEED_AUTH_TOKEN": PLANNER, "WEED_READ_TOKEN": VIEWER, "WEED_LOAD_EXAMPLES": "false"},
    )
    yield srv
    srv.stop()


@pytest.fixture
def rover() -> Iterator[int]:
    """Our simulator as a MAVLink rover waiting for an upload; yields its UDP port."""
    port = _free_udp()
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "app.cli",
            "simulate",
            str(MISSION),
            "--quiet",
            "--wait-upload",
            "--rate",
            "10",
            "--mavlink",
            f"udpin:127.0.0.1:{port}",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        cwd=REPO,
    )
    try:
        yield port
    finally:
        proc.kill()
        proc.wait(timeout=10)


def _link(c: httpx.Client, link_id: str) -> dict[str, Any]:
    r = c.get(f"/api/links/{link_id}")
    assert r.status_code == 200, r.text
    out: dict[str, Any] = r.json()
    return out


def test_a_planner_links_uploads_downloads_commands_and_the_session_is_a_run(
    guarded: Server, rover: int
) -> None:
    mission = json.loads(MISSION.read_text())
    with (
        guarded.client(headers=_bearer(PLANNER)) as c,
        guarded.client(headers=_bearer(VIEWER)) as viewer,
    ):
        mission_id = create(c, mission)
        assert viewer.post("/api/links", json={"endpoint": "udpout:127.0.0.1:9"}).status_code == 403
        bad = c.post("/api/links", json={"endpoint": "pigeon:1"})
        assert bad.status_code == 400 and "expected udpin:HOST:PORT" in bad.text
        # serial devices: missing, a path out of /dev, no device, no terminal (nothing written)
        for device, why in [
            ("/dev/ttyNOPE", "No such file"),
            ("/dev/../etc/passwd", "stays under /dev"),
            ("/dev/shm", "not a serial (character) device"),
            ("/dev/null", "configure port"),
        ]:
            bad = c.post("/api/links", json={"endpoint": f"{device},57600"})
            assert bad.status_code == 400 and device in bad.text and why in bad.text, bad.text
        r = c.post(
            "/api/links", json={"endpoint": f"udpout:127.0.0.1:{rover}", "mission_id": mission_id}
        )
        assert r.status_code == 201, r.text
        link_id, run_id = r.json()["id"], r.json()["run_id"]
        state = poll(
            lambda: _link(viewer, link_id),
            lambda s: s["status"] == "connected" and s["telemetry"]["lat"] is not None,
            "the vehicle connected with a position",
            timeout_s=60,
        )
        assert state["vehicle"]["autopilot"] == "MAV_AUTOPILOT_ARDUPILOTMEGA"
        assert state["vehicle"]["type"] == "MAV_TYPE_GROUND_ROVER"
        tel = state["telemetry"]
        assert tel["mode"] == "HOLD" and tel["armed"] is False and 0 < tel["link_quality"] <= 1

        up = c.post(f"/api/links/{link_id}/upload", json={"mission_id": mission_id})
        assert up.status_code == 200, up.text
        assert up.json()["items"] >= 1 + len(mission["routes"][0]["waypoints"])
        assert up.json()["verified"] == []  # acked, not read back
        down = c.post(f"/api/links/{link_id}/download")
        assert down.status_code == 201, down.text
        back = c.get(f"/api/missions/{down.json()['mission_id']}").json()
        got = [
            (round(w["lat"], 7), round(w["lon"], 7))
            for w in back["mission"]["routes"][0]["waypoints"]
        ]
        want = [(round(w["lat"], 7), round(w["lon"], 7)) for w in mission["routes"][0]["waypoints"]]
        assert got == want
        assert any("home" in n for n in down.json()["notes"])

        assert (
            viewer.post(f"/api/links/{link_id}/command", json={"command": "start"}).status_code
            == 403
        )
        for cmd in ({"command": "arm"}, {"command": "start"}):
            r = c.post(f"/api/links/{link_id}/command", json=cmd)
            assert r.status_code == 200 and r.json()["accepted"], r.text
        start = _link(c, link_id)["telemetry"]
        moved = poll(
            lambda: _link(viewer, link_id)["telemetry"],
            lambda t: (
                t["mode"] == "AUTO"
                and t["armed"]
                and abs(t["lat"] - start["lat"]) * 110_574 > 3.0  # [m] the route heads north
            ),
            "the rover drove 3 m in AUTO",
            timeout_s=60,
        )
        assert moved["mission_seq"] is not None
        r = c.post(f"/api/links/{link_id}/command", json={"command": "pause"})
        assert r.json()["accepted"], r.text
        poll(lambda: _link(viewer, link_id)["telemetry"], lambda t: t["mode"] == "HOLD", "HOLD", 30)
        # the event stream, as a viewer: telemetry snapshots and the link's events
        kinds: list[str] = []
        with viewer.stream("GET", f"/api/links/{link_id}/events", timeout=30) as events:
            t0 = time.monotonic()
            for line in events.iter_lines():
                if line.startswith("event: "):
                    kinds.append(line[7:])
                if time.monotonic() - t0 > 1.5 and "telemetry" in kinds:
                    break
        assert "telemetry" in kinds and "event" in kinds
        closed = c.delete(f"/api/links/{link_id}")
        assert closed.status_code == 200 and closed.json()["run_id"] == run_id
        run = poll(
            lambda: c.get(f"/api/runs/{run_id}").json(),
            lambda r: r["status"] == "completed",
            "the link's run completed",
            30,
        )
        assert run["source"] == "mavlink-link"
        log = c.get(f"/api/runs/{run_id}/log.mcap")
        assert log.status_code == 200
        traj = c.get(f"/api/runs/{run_id}/trajectory")
        assert traj.status_code == 200, traj.text
        # a run of the mission it was opened for, compared against its plan like any run
        assert run_id in [r["id"] for r in c.get(f"/api/missions/{mission_id}/runs").json()]
        comparison = c.get(f"/api/runs/{run_id}/comparison")
        assert comparison.status_code == 200, comparison.text
        assert comparison.json()["cross_track_m"]["max"] is not None
        log_events = viewer.get(f"/api/links/{link_id}")
        assert log_events.status_code == 404  # closed
    path = Path(guarded.data_dir) / "runs" / f"{run_id}.mcap"
    data = read_run(path if path.exists() else _save(log.content, guarded.data_dir))
    assert len(data.t_s) > 10
    assert data.info.source == "mavlink-link"
    assert max(data.y_m) - min(data.y_m) > 2.5  # the log holds the drive the telemetry showed


def _save(content: bytes, where: Path) -> Path:
    path = Path(where) / "downloaded-link.mcap"
    path.write_bytes(content)
    return path
