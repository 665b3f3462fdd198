"""The service around the API: health, config, OpenAPI, the UI and the vendor whitelist."""

from __future__ import annotations

import socket

import httpx
from api_samples import small_mission
from api_server import Server

from weed_core import _native


def test_health_reports_version_and_an_empty_queue(client: httpx.Client) -> None:
    body = client.get("/api/health").json()
    assert body["status"] == "ok"
    assert body["version"]
    assert body["runs_running"] >= 0 and body["queue"] >= 0
    # the server runs the build the test process runs (same install, same environment)
    assert body["simulator_build"] == _native.mode()


def test_config_gives_tiles_replay_and_limits(client: httpx.Client) -> None:
    body = client.get("/api/config").json()
    assert body["tile_url"] == ""
    assert body["replay_url"].startswith("http://127.0.0.1:")
    assert body["limits"]["max_body_bytes"] > 0
    assert body["limits"]["queue_size"] >= 1


def test_openapi_lists_the_contract_paths(client: httpx.Client) -> None:
    paths = client.get("/openapi.json").json()["paths"]
    for p in (
        "/api/health",
        "/api/missions",
        "/api/missions/{mission_id}",
        "/api/missions/import",
        "/api/missions/{mission_id}/export",
        "/api/missions/{mission_id}/runs",
        "/api/runs/{run_id}",
        "/api/runs/{run_id}/log.mcap",
    ):
        assert p in paths, p


def test_index_page_is_served_as_html(client: httpx.Client) -> None:
    r = client.get("/")
    assert r.status_code == 200
    assert r.headers["content-type"].startswith("text/html")
    assert "<html" in r.text.lower()


def test_vendor_files_have_browser_types(client: httpx.Client) -> None:
    expected = {
        "/vendor/leaflet/dist/leaflet.js": "text/javascript",
        "/vendor/leaflet/dist/leaflet.css": "text/css",
        "/vendor/leaflet/dist/images/marker-icon.png": "image/png",
        "/vendor/@geoman-io/leaflet-geoman-free/dist/leaflet-geoman.js": "text/javascript",
        "/vendor/@geoman-io/leaflet-geoman-free/dist/leaflet-geoman.css": "text/css",
        "/vendor/uplot/dist/uPlot.esm.js": "text/javascript",
        "/vendor/uplot/dist/uPlot.min.css": "text/css",
    }
    for path, media in expected.items():
        r = client.get(path)
        assert r.status_code == 200, path
        assert r.headers["content-type"].split(";")[0] == media, path
        assert len(r.content) > 100, path


def test_vendor_serves_only_the_whitelisted_dist_folders(client: httpx.Client) -> None:
    for path in (
        "/vendor/leaflet/package.json",
        "/vendor/lodash/lodash.js",
        "/vendor/leaflet/dist/nothing-here.js",
        "/vendor/",
    ):
        r = client.get(path)
        assert r.status_code == 404, path
        assert r.json()["detail"]["message"]


def _raw_get(server: Server, path: str) -> tuple[int, bytes]:
    """Send a request line exactly as written (no client-side normalisation of ``..``)."""
    host, port = server.url.removeprefix("http://").split(":")
    with socket.create_connection((host, int(port)), timeout=10) as s:
        s.sendall(f"GET {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n".encode())
        data = b""
        while chunk := s.recv(65536):
            data += chunk
    status = int(data.split(b" ", 2)[1])
    return status, data


def test_path_traversal_cannot_leave_the_served_folders(server: Server) -> None:
    for path in (
        "/vendor/leaflet/dist/../../../package.json",
        "/vendor/leaflet/dist/%2e%2e/%2e%2e/%2e%2e/pyproject.toml",
        "/vendor/leaflet/dist/..%2f..%2f..%2fpyproject.toml",
        "/vendor/leaflet/dist/%00",
        "/../pyproject.toml",
        "/%2e%2e/pyproject.toml",
        "/static/../pyproject.toml",
        "/..%2fpyproject.toml",
    ):
        status, data = _raw_get(server, path)
        assert status in (400, 404), (path, status)
        assert b"[project]" not in data and b'"dependencies"' not in data, path


def test_unknown_api_path_is_a_404_with_a_message(client: httpx.Client) -> None:
    r = client.get("/api/nothing")
    assert r.status_code == 404
    assert r.json()["detail"]["message"]


def test_wrong_method_is_a_405_with_a_message(client: httpx.Client) -> None:
    r = client.patch("/api/health")
    assert r.status_code == 405
    assert r.json()["detail"]["message"]


def test_openapi_says_a_credential_is_optional_when_access_control_is_off(
    client: httpx.Client,
) -> None:
    doc = client.get("/openapi.json").json()
    op = doc["paths"]["/api/missions"]["post"]
    assert op["security"] == [{"bearerToken": []}, {"sessionCookie": []}, {}]
    assert "401" not in op["responses"]  # the guard cannot answer it
    assert {"403", "421"} <= set(op["responses"])
    assert client.post("/api/missions", json=small_mission()).status_code == 201
