"""Failed credentials are throttled per real client: forwarded headers only from trusted
proxies, bearer tokens like sign-ins, a right token never locked out, refusals close."""

from __future__ import annotations

import socket
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from api_server import Server, start_server

TOKEN = "throttle-token-" + "z" * 24
MAX_FAILURES = 10


def _serve(tmp_path: Path, **env: str) -> Server:
    return start_server(
        tmp_path / "data", env={"WEED_AUTH_TOKEN": TOKEN, "WEED_LOAD_EXAMPLES": "false", **env}
    )


@pytest.fixture
def server(tmp_path: Path) -> Iterator[Server]:
    srv = _serve(tmp_path)
    yield srv
    srv.stop()


def _sign_in(c: httpx.Client, token: str, forwarded: str | None = None) -> int:
    headers = {"X-Forwarded-For": forwarded} if forwarded else {}
    return c.post("/api/auth/login", json={"token": token}, headers=headers).status_code


def test_a_rotated_forwarded_for_from_an_untrusted_peer_is_ignored(server: Server) -> None:
    with server.client(headers={"Origin": server.url}) as c:
        codes = [_sign_in(c, f"guess{i}", f"198.51.100.{i}") for i in range(MAX_FAILURES + 3)]
    assert codes[:MAX_FAILURES] == [401] * MAX_FAILURES
    assert codes[MAX_FAILURES:] == [429] * 3


def test_behind_a_trusted_proxy_each_client_is_counted_apart(tmp_path: Path) -> None:
    srv = _serve(tmp_path, WEED_TRUSTED_PROXIES="127.0.0.1,::1")
    try:
        with srv.client(headers={"Origin": srv.url}) as c:
            attacker = [_sign_in(c, f"guess{i}", "198.51.100.7") for i in range(MAX_FAILURES + 1)]
            assert attacker[-1] == 429
            # Another user behind the same proxy is not locked out by the attacker.
            assert _sign_in(c, "typo", "198.51.100.8") == 401
            assert _sign_in(c, TOKEN, "198.51.100.8") == 200
    finally:
        srv.stop()


def test_wrong_bearer_tokens_are_throttled_and_the_right_one_still_passes(server: Server) -> None:
    with server.client() as c:
        codes = [
            c.get("/api/missions", headers={"Authorization": f"Bearer guess{i}"}).status_code
            for i in range(MAX_FAILURES + 2)
        ]
        assert codes[:MAX_FAILURES] == [401] * MAX_FAILURES
        assert codes[MAX_FAILURES:] == [429, 429]
        r = c.get("/api/missions", headers={"Authorization": "Bearer guess-again"})
        assert r.status_code == 429 and int(r.headers["retry-after"]) > 0
        assert "too many failed credentials" in r.json()["detail"]["message"]
        ok = c.get("/api/missions", headers={"Authorization": f"Bearer {TOKEN}"})
        assert ok.status_code == 200


def test_a_refused_request_closes_its_connection_instead_of_waiting_for_its_body(
    server: Server,
) -> None:
    host, port = server.url.removeprefix("http://").split(":")
    with socket.create_connection((host, int(port)), timeout=10) as s:
        # Announce a large body, send a few bytes of it, and keep the connection open.
        s.sendall(
            f"POST /api/missions HTTP/1.1\r\nHost: {host}:{port}\r\n"
            "Content-Type: application/json\r\nContent-Length: 1000000\r\n\r\n{".encode()
        )
        received = b""
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            chunk = s.recv(65536)
            if not chunk:
                break  # the server closed: what the test wants
            received += chunk
        else:
            pytest.fail("the server kept the refused connection open")
    assert received.startswith(b"HTTP/1.1 401"), received[:80]
    assert b"connection: close" in received.lower()


def test_a_trusted_proxy_that_is_not_an_address_stops_the_start(tmp_path: Path) -> None:
    with pytest.raises(RuntimeError, match="WEED_TRUSTED_PROXIES: 'nginx' is not an IP"):
        _serve(tmp_path, WEED_TRUSTED_PROXIES="nginx")
