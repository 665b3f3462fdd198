"""Issue 12 case 4: slow, stalled and idle clients lose their connection; a per-address cap.

Raw sockets against a real ``weed serve`` whose timeouts are set short through the settings
(``WEED_HEADER_TIMEOUT_S`` and friends), so each case takes a second or two, not the 10 s
and 30 s of the defaults.
"""

from __future__ import annotations

import socket
import time
from collections.abc import Iterator

import pytest
from api_server import Server, serving

HEADER_TIMEOUT_S = 1.0
BODY_TIMEOUT_S = 1.5
PER_CLIENT = 6
ENV = {
    "WEED_HEADER_TIMEOUT_S": str(HEADER_TIMEOUT_S),
    "WEED_BODY_TIMEOUT_S": str(BODY_TIMEOUT_S),
    "WEED_KEEP_ALIVE_TIMEOUT_S": "1",
    "WEED_MAX_CONNECTIONS_PER_CLIENT": str(PER_CLIENT),
    "WEED_LOAD_EXAMPLES": "false",
}


@pytest.fixture(scope="module")
def slow_server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    """A server with short client timeouts and a small per-address cap."""
    yield from serving(tmp_path_factory.mktemp("slow") / "data", ENV)


def _connect(server: Server) -> socket.socket:
    host, port = server.url.removeprefix("http://").split(":")
    sock = socket.create_connection((host, int(port)), timeout=10)
    return sock


def _read_until_closed(sock: socket.socket, limit_s: float = 8.0) -> tuple[bytes, float]:
    """Everything the server sends until it closes, and how long that took."""
    start = time.monotonic()
    sock.settimeout(limit_s)
    received = b""
    while True:
        try:
            chunk = sock.recv(65536)
        except TimeoutError:
            pytest.fail(f"connection still open after {limit_s} s; got {received[:200]!r}")
        except ConnectionResetError:
            break
        if not chunk:
            break
        received += chunk
    return received, time.monotonic() - start


def test_a_client_that_sends_nothing_is_dropped_with_408(slow_server: Server) -> None:
    with _connect(slow_server) as sock:
        received, took = _read_until_closed(sock)
    assert received.startswith(b"HTTP/1.1 408")
    assert b"request headers not received within 1 s" in received
    assert HEADER_TIMEOUT_S * 0.8 <= took < HEADER_TIMEOUT_S + 2


def test_half_a_request_line_is_dropped(slow_server: Server) -> None:
    with _connect(slow_server) as sock:
        sock.sendall(b"GET /api/hea")
        received, took = _read_until_closed(sock)
    assert received.startswith(b"HTTP/1.1 408")
    assert took < HEADER_TIMEOUT_S + 2


def test_headers_trickled_a_byte_at_a_time_do_not_extend_the_deadline(slow_server: Server) -> None:
    request = b"GET /api/health HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: " + b"a" * 200
    with _connect(slow_server) as sock:
        start = time.monotonic()
        closed = False
        for byte in request:
            try:
                sock.sendall(bytes([byte]))
            except (BrokenPipeError, ConnectionResetError):
                closed = True
                break
            time.sleep(0.05)
            if time.monotonic() - start > HEADER_TIMEOUT_S + 3:
                break
        if not closed:
            received, _ = _read_until_closed(sock)
            assert received.startswith(b"HTTP/1.1 408")
    assert time.monotonic() - start < HEADER_TIMEOUT_S + 3


def test_a_stalled_body_is_dropped(slow_server: Server) -> None:
    head = (
        b"POST /api/missions HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
        b"Content-Length: 1000\r\n\r\n"
    )
    with _connect(slow_server) as sock:
        sock.sendall(head + b'{"name": "half')
        received, took = _read_until_closed(sock)
    assert not received.startswith(b"HTTP/1.1 2")  # never stored
    assert BODY_TIMEOUT_S * 0.8 <= took < BODY_TIMEOUT_S + 2


def test_a_slow_but_steady_body_is_not_dropped(slow_server: Server) -> None:
    body = b"x" * 12
    head = (
        b"POST /api/missions/validate HTTP/1.1\r\nHost: 127.0.0.1\r\n"
        b"Content-Type: application/json\r\n"
        b"Connection: close\r\nContent-Length: " + str(len(body)).encode() + b"\r\n\r\n"
    )
    with _connect(slow_server) as sock:
        sock.sendall(head)
        for i in range(len(body)):  # 12 x 0.25 s = 3 s in all, never 1.5 s without a byte
            sock.sendall(body[i : i + 1])
            time.sleep(0.25)
        received, _ = _read_until_closed(sock)
    # The body arrived whole and was answered (it is not JSON, so a 400 saying so).
    assert received.startswith(b"HTTP/1.1 400")
    assert b"malformed JSON" in received


def test_an_idle_keep_alive_connection_is_closed(slow_server: Server) -> None:
    with _connect(slow_server) as sock:
        sock.sendall(b"GET /api/health HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
        received, took = _read_until_closed(sock)
    assert received.startswith(b"HTTP/1.1 200")
    assert b'"status":"ok"' in received
    assert took < 4


def test_connections_per_address_are_capped(slow_server: Server) -> None:
    held = [_connect(slow_server) for _ in range(PER_CLIENT)]
    try:
        time.sleep(0.2)  # let the server count them
        with _connect(slow_server) as extra:
            received, took = _read_until_closed(extra)
        assert received.startswith(b"HTTP/1.1 503")
        assert b"too many connections from your address" in received
        assert took < 1.0
    finally:
        for sock in held:
            sock.close()
    time.sleep(0.3)  # the slots are free again once those close
    with _connect(slow_server) as sock:
        sock.sendall(b"GET /api/health HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n")
        received, _ = _read_until_closed(sock)
    assert received.startswith(b"HTTP/1.1 200")
