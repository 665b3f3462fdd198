"""The replay's own (viser) port lets in the app's relay and, without access control, only
tabs of its own page from this machine: another site's page, a rebound host name, or (with a
token) anything but the relay gets no scene and no run list."""

from __future__ import annotations

import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

from app.replay.gate import KEY_HEADER, ReplayGate
from app.replay.headless import HeadlessClient
from app.replay.server import ReplayServer
from weed_core.runlog.data import RunData

POLICY_VIOLATION = 1008


def test_the_relay_key_lets_in_and_a_wrong_one_does_not() -> None:
    gate = ReplayGate(direct=False)
    assert gate.refusal({KEY_HEADER: gate.key}) is None
    assert "not valid" in str(gate.refusal({KEY_HEADER: "guess"}))
    assert "through the app" in str(gate.refusal({"Host": "127.0.0.1:8081"}))


def test_a_direct_tab_needs_a_loopback_host_and_its_own_or_the_apps_origin() -> None:
    gate = ReplayGate(app_origins=frozenset({"http://127.0.0.1:8000"}))
    own = {"Host": "127.0.0.1:8081", "Origin": "http://127.0.0.1:8081"}
    assert gate.refusal(own) is None
    assert gate.refusal({"Host": "localhost:8081"}) is None  # a program: no Origin
    assert gate.refusal({"Host": "127.0.0.1:8081", "Origin": "http://127.0.0.1:8000"}) is None
    foreign = {"Host": "127.0.0.1:8081", "Origin": "https://evil.example"}
    assert "Origin 'https://evil.example'" in str(gate.refusal(foreign))
    # DNS rebinding: the page's own origin, under a name that now points here.
    rebound = {"Host": "evil.example:8081", "Origin": "http://evil.example:8081"}
    assert "host 'evil.example'" in str(gate.refusal(rebound))
    assert "not valid" in str(gate.refusal({**own, KEY_HEADER: "guess"}))


def _served(gate: ReplayGate, run: RunData) -> Iterator[tuple[ReplayServer, str]]:
    server = ReplayServer(host="127.0.0.1", port=0, gate=gate)
    try:
        yield server, f"ws://127.0.0.1:{server.port}{server.open('square', run)}"
    finally:
        server.stop()


@pytest.fixture
def open_gate(square_run: RunData) -> Iterator[tuple[ReplayServer, str]]:
    yield from _served(ReplayGate(), square_run)


@pytest.fixture
def relay_only(square_run: RunData) -> Iterator[tuple[ReplayServer, str]]:
    yield from _served(ReplayGate(direct=False), square_run)


@dataclass(frozen=True)
class Outcome:
    """What a tab got before the test hung up."""

    scene: bool  # the run's track arrived
    run_list: bool  # the Run dropdown arrived
    close_code: int | None  # how the server closed the connection (None: it did not)
    close_reason: str


def _outcome(url: str, headers: dict[str, str] | None = None) -> Outcome:
    """Connect, then wait until the scene arrives or the server closes the connection."""
    client = HeadlessClient(url, headers)
    deadline = time.monotonic() + 15
    while time.monotonic() < deadline and client.close_code is None:
        if client.saw("/run/track"):
            break
        time.sleep(0.05)
    seen = Outcome(
        client.saw("/run/track"), client.saw("Run"), client.close_code, client.close_reason
    )
    client.close()
    return seen


def test_another_sites_page_gets_no_scene(open_gate: tuple[ReplayServer, str]) -> None:
    server, url = open_gate
    refused = _outcome(url, {"Origin": "https://evil.example"})
    assert refused.close_code == POLICY_VIOLATION
    assert "evil.example" in refused.close_reason
    assert not refused.scene and not refused.run_list
    assert server.views() == {}


def test_the_replays_own_page_and_local_programs_get_the_scene(
    open_gate: tuple[ReplayServer, str],
) -> None:
    server, url = open_gate
    own = _outcome(url, {"Origin": f"http://127.0.0.1:{server.port}"})
    assert own.scene and own.close_code is None
    assert _outcome(url).scene


def test_behind_access_control_only_the_relay_gets_the_scene(
    relay_only: tuple[ReplayServer, str],
) -> None:
    server, url = relay_only
    for headers in (None, {"Origin": f"http://127.0.0.1:{server.port}"}, {KEY_HEADER: "x"}):
        refused = _outcome(url, headers)
        assert refused.close_code == POLICY_VIOLATION, headers
        assert not refused.scene
    assert _outcome(url, {KEY_HEADER: server.gate.key}).scene


def test_the_apps_replay_port_refuses_direct_tabs_when_a_token_is_set(tmp_path: Path) -> None:
    import sys

    import httpx

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "api"))
    from api_server import free_port, start_server
    from runlog_util import write_synthetic

    token = "gate-token-" + "g" * 24
    replay_port = free_port()
    srv = start_server(
        tmp_path / "data",
        env={
            "WEED_AUTH_TOKEN": token,
            "WEED_REPLAY_PORT": str(replay_port),
            "WEED_LOAD_EXAMPLES": "false",
        },
    )
    try:
        log = tmp_path / "robot.mcap"
        write_synthetic(log, duration_s=20.0)
        with srv.client(headers={"Authorization": f"Bearer {token}"}) as c:
            r = c.post("/api/runs/import", files={"file": ("robot.mcap", log.read_bytes())})
            run_id = r.json()["id"]
            assert c.get(f"/api/runs/{run_id}/replay").status_code == 200  # loads the run
            port = c.get("/api/config").json().get("replay_port", replay_port)
        direct = f"ws://127.0.0.1:{port}/run/{run_id}"
        for headers in (None, {"Origin": "https://evil.example"}):
            refused = _outcome(direct, headers)
            assert refused.close_code == POLICY_VIOLATION
            assert not refused.scene
        assert httpx.get(f"{srv.url}/api/health").status_code == 200
    finally:
        srv.stop()
