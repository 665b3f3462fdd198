"""The reads answered from memory (app.hotreads): the same answers as the routes, never stale.

The first GET after a write goes through the route and fills the cache; the next ones are sent
from memory. Each check below reads twice, so both ways are covered.
"""

from __future__ import annotations

import json
import socket
import threading
from typing import Any

import httpx
from api_samples import small_mission
from api_server import Server


def _twice(client: httpx.Client, path: str) -> httpx.Response:
    """GET ``path`` twice (route, then memory); both answers must be the same."""
    first, second = client.get(path), client.get(path)
    assert first.status_code == second.status_code, path
    assert first.content == second.content, path
    drop = {"date"}
    assert {k: v for k, v in first.headers.items() if k not in drop} == {
        k: v for k, v in second.headers.items() if k not in drop
    }, path
    return second


def _listed(client: httpx.Client, ident: str) -> dict[str, Any] | None:
    rows = {m["id"]: m for m in _twice(client, "/api/missions").json()}
    return rows.get(ident)


def test_memory_answers_match_the_routes(client: httpx.Client) -> None:
    ident = client.post("/api/missions", json=small_mission("same")).json()["id"]
    one = _twice(client, f"/api/missions/{ident}")
    assert one.headers["etag"] == f'"{ident}-1"'
    assert one.headers["content-type"] == "application/json"
    assert int(one.headers["content-length"]) == len(one.content)
    listed = _twice(client, "/api/missions")
    assert listed.headers["content-type"] == "application/json"
    health = _twice(client, "/api/health")
    assert health.headers["content-type"] == "application/json"
    # FastAPI's JSONResponse encoding: compact separators, in the route's key order.
    assert health.content == json.dumps(health.json(), separators=(",", ":")).encode()
    assert list(health.json()) == ["status", "version", "simulator_build", "runs_running", "queue"]


def test_every_write_shows_in_the_next_read(client: httpx.Client) -> None:
    r = client.post("/api/missions", json=small_mission("first"))
    ident, tag = r.json()["id"], r.headers["etag"]
    assert _twice(client, f"/api/missions/{ident}").json()["mission"]["name"] == "first"
    row = _listed(client, ident)
    assert row is not None and (row["name"], row["revision"]) == ("first", 1)

    saved = client.put(
        f"/api/missions/{ident}", json=small_mission("second", n=5), headers={"If-Match": tag}
    )
    assert saved.status_code == 200, saved.text
    got = _twice(client, f"/api/missions/{ident}")
    assert got.headers["etag"] == f'"{ident}-2"'
    assert got.json()["mission"]["name"] == "second"
    row = _listed(client, ident)
    assert row is not None and (row["name"], row["revision"], row["waypoint_count"]) == (
        "second",
        2,
        5,
    )

    restored = client.post(
        f"/api/missions/{ident}/revisions/1/restore", headers={"If-Match": saved.headers["etag"]}
    )
    assert restored.status_code == 200, restored.text
    got = _twice(client, f"/api/missions/{ident}")
    assert (got.headers["etag"], got.json()["mission"]["name"]) == (f'"{ident}-3"', "first")
    row = _listed(client, ident)
    assert row is not None and (row["name"], row["revision"]) == ("first", 3)

    files = {"file": ("other.mission.json", json.dumps(small_mission("imported")).encode())}
    other = client.post("/api/missions/import", files=files)
    assert other.status_code == 201, other.text
    other_id = other.json()["id"]
    assert _listed(client, other_id) is not None
    # A write to one mission leaves the others' answers right.
    assert _twice(client, f"/api/missions/{ident}").headers["etag"] == f'"{ident}-3"'

    assert client.delete(f"/api/missions/{ident}").status_code == 200
    assert _twice(client, f"/api/missions/{ident}").status_code == 404
    assert _listed(client, ident) is None
    assert _twice(client, f"/api/missions/{other_id}").json()["mission"]["name"] == "imported"


def test_reads_during_saves_never_go_back_past_an_answered_save(client: httpx.Client) -> None:
    """Readers hammer the mission while a writer saves: no read started after a save was
    answered may show an older revision (the ETag and the body agree, too)."""
    r = client.post("/api/missions", json=small_mission("race"))
    ident, tag = r.json()["id"], r.headers["etag"]
    acked = 1
    done = threading.Event()
    failures: list[str] = []

    def read(base_url: str) -> None:
        with httpx.Client(base_url=base_url, timeout=30) as c:
            while not done.is_set():
                floor = acked
                got = c.get(f"/api/missions/{ident}")
                body = got.json()
                if (
                    body["revision"] < floor
                    or got.headers["etag"] != f'"{ident}-{body["revision"]}"'
                ):
                    failures.append(f"read {got.headers['etag']} rev {body['revision']} < {floor}")
                floor = acked
                row = {m["id"]: m for m in c.get("/api/missions").json()}[ident]
                if row["revision"] < floor:
                    failures.append(f"list rev {row['revision']} < {floor}")

    readers = [threading.Thread(target=read, args=(str(client.base_url),)) for _ in range(3)]
    for t in readers:
        t.start()
    try:
        for i in range(30):
            saved = client.put(
                f"/api/missions/{ident}", json=small_mission(f"race {i}"), headers={"If-Match": tag}
            )
            assert saved.status_code == 200, saved.text
            tag, acked = saved.headers["etag"], saved.json()["revision"]
    finally:
        done.set()
        for t in readers:
            t.join()
    assert not failures, failures[:5]
    assert client.get(f"/api/missions/{ident}").json()["revision"] == 31


def test_a_read_declaring_an_oversize_body_is_still_413(server: Server) -> None:
    """Memory answers only requests without a body: the body limit keeps its say."""
    limit = httpx.get(f"{server.url}/api/config").json()["limits"]["max_body_bytes"]
    host, port = server.url.removeprefix("http://").split(":")
    for path in ("/api/health", "/api/missions"):
        httpx.get(f"{server.url}{path}")  # in memory now
        with socket.create_connection((host, int(port)), timeout=20) as s:
            head = f"GET {path} HTTP/1.1\r\nHost: {host}\r\nContent-Length: {limit + 1}\r\n\r\n"
            s.sendall(head.encode())
            data = b""
            while b"}}" not in data and (chunk := s.recv(65536)):
                data += chunk
        assert data.startswith(b"HTTP/1.1 413"), data[:200]
