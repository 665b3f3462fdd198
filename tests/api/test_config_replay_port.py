"""What ``/api/config`` and ``/openapi.json`` tell a client is what the running server does."""

from __future__ import annotations

import socket
import urllib.parse
from pathlib import Path

import httpx
from api_server import Server, serving


def test_config_names_the_port_the_replay_really_took_when_its_own_was_busy(
    tmp_path: Path,
) -> None:
    # Something else holds the configured replay port: viser takes the next free one, and
    # the link the UI builds must lead there, not to the busy port.
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        taken = busy.getsockname()[1]
        for server in serving(tmp_path / "data", {"WEED_REPLAY_PORT": str(taken)}):
            with server.client() as c:
                url = c.get("/api/config").json()["replay_url"]
            port = urllib.parse.urlsplit(url).port
            assert port is not None and port != taken, url
            # The named port answers with the replay's page.
            page = httpx.get(f"http://127.0.0.1:{port}/", timeout=10)
            assert page.status_code == 200 and "<html" in page.text.lower()


def test_openapi_generation_logs_no_duplicate_operation_ids(server: Server) -> None:
    with server.client() as c:
        doc = c.get("/openapi.json").json()
    ids = [op["operationId"] for path in doc["paths"].values() for op in path.values()]
    assert len(ids) == len(set(ids)), sorted(i for i in ids if ids.count(i) > 1)
    # HEAD of a tile stays documented, under its own id.
    assert {"get", "head"} <= set(doc["paths"]["/tiles/{name}/{z}/{x}/{y}.{ext}"])
    assert "Duplicate Operation ID" not in server.log()
