"""The deployment's access control: ``weed serve`` as docker-compose.yml starts it, for real.

There is no Docker engine here, so the server runs with the environment Compose resolves from
docker-compose.yml (with ``WEED_PUBLISH_ADDR=0.0.0.0``) and the image's command line
(``--host 0.0.0.0``), with only the data folder and ports moved to temporary ones.
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from api_samples import small_mission
from api_server import Server, free_port, serving, start_server

REPO = Path(__file__).resolve().parents[2]


def _compose_environment() -> dict[str, str]:
    """The ``weed`` service's environment as Compose resolves it, published on 0.0.0.0."""
    compose = pytest.importorskip("compose")  # the compose-go package ships the binary
    binary = Path(compose.__file__).parent / "docker-compose"
    env = {k: v for k, v in os.environ.items() if not k.startswith("WEED_")}
    env["WEED_PUBLISH_ADDR"] = "0.0.0.0"
    r = subprocess.run(
        [str(binary), "-f", str(REPO / "docker-compose.yml"), "config", "--format", "json"],
        capture_output=True,
        text=True,
        cwd=REPO,
        env=env,
        timeout=60,
    )
    assert r.returncode == 0, r.stderr
    service = json.loads(r.stdout)["services"]["weed"]
    assert {p.get("host_ip") for p in service["ports"]} == {"0.0.0.0"}
    assert service["command"][-4:-2] == ["--host", "0.0.0.0"]
    resolved: dict[str, str] = {k: str(v) for k, v in service["environment"].items()}
    return resolved


def _served_env() -> dict[str, str]:
    env = _compose_environment()
    env.pop("WEED_DATA_DIR")  # the test's folder instead of the volume
    env.pop("WEED_PORT")  # --port (a free one) instead
    env["WEED_REPLAY_PORT"] = str(free_port())
    env["WEED_LOAD_EXAMPLES"] = "false"
    return env


@pytest.fixture(scope="module")
def deployed(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    """``weed serve --host 0.0.0.0`` with the compose file's environment and no token."""
    yield from serving(
        tmp_path_factory.mktemp("deploy") / "data", env=_served_env(), args=["--host", "0.0.0.0"]
    )


def _token(srv: Server) -> str:
    return (srv.data_dir / "auth-token").read_text().strip()


def test_compose_deployment_refuses_unauthenticated_requests(deployed: Server) -> None:
    with deployed.client() as c:
        for path in ("/api/missions", "/api/config", "/openapi.json", "/replay/"):
            r = c.get(path)
            assert r.status_code == 401, (path, r.text)
            assert "sign in required" in r.json()["detail"]["message"]
        r = c.post("/api/missions", json=small_mission("intruder"))
        assert r.status_code == 401
        assert c.get("/api/health").status_code == 200  # the container's health check


def test_compose_deployment_answers_with_the_generated_token(deployed: Server) -> None:
    headers = {"Authorization": f"Bearer {_token(deployed)}"}
    with deployed.client(headers=headers) as c:
        r = c.post("/api/missions", json=small_mission("from the team"))
        assert r.status_code == 201, r.text
        assert any(m["name"] == "from the team" for m in c.get("/api/missions").json())


def test_generated_token_is_owner_only_and_printed_once(tmp_path: Path) -> None:
    first = start_server(tmp_path / "data", env=_served_env(), args=["--host", "0.0.0.0"])
    try:
        path = first.data_dir / "auth-token"
        assert path.stat().st_mode & 0o777 == 0o600
        token = _token(first)
        assert len(token) >= 32
        assert first.log().count(token) == 1
    finally:
        first.stop()
    # A second start on the same data folder keeps the token and does not print it again.
    again = start_server(first.data_dir, env=_served_env(), args=["--host", "0.0.0.0"])
    try:
        assert _token(again) == token
        assert token not in again.log()
        assert "the access token is in" in again.log()
        with again.client(headers={"Authorization": f"Bearer {token}"}) as c:
            assert c.get("/api/missions").status_code == 200
    finally:
        again.stop()


def test_the_replay_server_listens_on_loopback_only_behind_access_control(
    tmp_path: Path,
) -> None:
    env = _served_env()
    srv = start_server(tmp_path / "data", env=env, args=["--host", "0.0.0.0"])
    try:
        replay_port = int(env["WEED_REPLAY_PORT"])
        addr = _outward_address()
        if addr is None:
            pytest.skip("this machine has no non-loopback address to try")
        # The app itself is reachable on the outward address (and still wants a sign-in)...
        port = int(srv.url.rsplit(":", 1)[1])
        r = httpx.get(f"http://{addr}:{port}/api/missions", timeout=10)
        assert r.status_code in (401, 421)
        # ...the viser port is not: only the app's proxy, on loopback, reaches it.
        with pytest.raises(OSError), socket.create_connection((addr, replay_port), timeout=3):
            pass
        with socket.create_connection(("127.0.0.1", replay_port), timeout=3):
            pass
    finally:
        srv.stop()


def test_a_configured_token_is_used_and_none_is_generated(tmp_path: Path) -> None:
    token = "team-secret-" + "k" * 20
    srv = start_server(
        tmp_path / "data",
        env={**_served_env(), "WEED_AUTH_TOKEN": token},
        args=["--host", "0.0.0.0"],
    )
    try:
        assert not (srv.data_dir / "auth-token").exists()
        assert token not in srv.log()
        with srv.client() as c:
            assert c.get("/api/missions").status_code == 401
            ok = c.get("/api/missions", headers={"Authorization": f"Bearer {token}"})
            assert ok.status_code == 200
    finally:
        srv.stop()


def test_a_too_short_token_stops_the_start_with_a_clear_message(tmp_path: Path) -> None:
    weed = Path(sys.executable).with_name("weed")
    r = subprocess.run(
        [str(weed), "serve", "--port", str(free_port()), "--data", str(tmp_path / "data")],
        env={**os.environ, "WEED_AUTH_TOKEN": "short"},
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2
    assert "WEED_AUTH_TOKEN is too short (5 characters)" in r.stderr
    assert "Traceback" not in r.stderr


def _outward_address() -> str | None:
    """An address of this machine other machines could use, if it has one."""
    try:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            s.connect(("192.0.2.1", 9))  # TEST-NET: nothing is sent, the route picks the source
            addr: str = s.getsockname()[0]
    except OSError:
        return None
    return None if addr.startswith("127.") else addr
