"""Conditional GETs of the polled reads: ETag, Cache-Control and 304 Not Modified.

Each read is asked twice: the first goes through the route (which fills the cache), the second
is answered from memory (app.hotreads); a server with ``WEED_FAST_READS=0`` answers every one
through the routes. All three must send the same status, headers and body.
"""

from __future__ import annotations

from collections.abc import Iterator

import httpx
import pytest
from api_samples import small_mission
from api_server import Server, serving

VARYING = {"date", "server"}  # added by uvicorn to every answer


@pytest.fixture(scope="module")
def plain(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    """A server without the memory answers: plain FastAPI routes."""
    yield from serving(tmp_path_factory.mktemp("plain") / "data", {"WEED_FAST_READS": "0"})


def _parts(r: httpx.Response) -> tuple[int, dict[str, str], bytes]:
    return r.status_code, {k: v for k, v in r.headers.items() if k not in VARYING}, r.content


def _revalidated(c: httpx.Client, path: str) -> None:
    """A poll with the ETag gets a bodiless 304 (route and memory alike); a stale tag gets 200."""
    full = c.get(path)
    assert full.status_code == 200, full.text
    tag = full.headers["etag"]
    assert full.headers["cache-control"] == "no-cache"
    for held in (tag, f"W/{tag}", f'"other", {tag}', "*"):
        for _ in range(2):  # the route, then memory
            r = c.get(path, headers={"If-None-Match": held})
            assert r.status_code == 304, (path, held, r.status_code)
            assert r.content == b""
            assert r.headers["etag"] == tag
            assert r.headers["cache-control"] == "no-cache"
    stale = c.get(path, headers={"If-None-Match": '"stale"'})
    assert _parts(stale) == _parts(full)


def test_mission_list_and_mission_answer_304_to_their_etag(client: httpx.Client) -> None:
    ident = client.post("/api/missions", json=small_mission("tagged")).json()["id"]
    _revalidated(client, "/api/missions")
    _revalidated(client, f"/api/missions/{ident}")
    assert client.get(f"/api/missions/{ident}").headers["etag"] == f'"{ident}-1"'


def test_a_write_changes_the_etag_so_the_next_poll_gets_the_new_body(
    client: httpx.Client,
) -> None:
    r = client.post("/api/missions", json=small_mission("before"))
    ident, tag = r.json()["id"], r.headers["etag"]
    list_tag = client.get("/api/missions").headers["etag"]
    saved = client.put(
        f"/api/missions/{ident}", json=small_mission("after"), headers={"If-Match": tag}
    )
    assert saved.status_code == 200, saved.text
    got = client.get(f"/api/missions/{ident}", headers={"If-None-Match": tag})
    assert got.status_code == 200 and got.json()["mission"]["name"] == "after"
    assert got.headers["etag"] == f'"{ident}-2"'
    listed = client.get("/api/missions", headers={"If-None-Match": list_tag})
    assert listed.status_code == 200
    assert {m["id"]: m["name"] for m in listed.json()}[ident] == "after"
    assert listed.headers["etag"] != list_tag


def test_health_is_never_kept(client: httpx.Client) -> None:
    for _ in range(2):
        r = client.get("/api/health")
        assert r.status_code == 200
        assert r.headers["cache-control"] == "no-store"
        assert "etag" not in r.headers


def test_plain_routes_answer_exactly_as_memory_does(client: httpx.Client, plain: Server) -> None:
    """The same mission on both servers: the same headers and bodies, 304s included."""
    mission = small_mission("same everywhere")
    with plain.client() as p:
        a = client.post("/api/missions", json=mission).json()["id"]
        b = p.post("/api/missions", json=mission).json()["id"]
        _revalidated(p, "/api/missions")
        _revalidated(p, f"/api/missions/{b}")
        fast = [client.get(f"/api/missions/{a}") for _ in range(2)]  # route, memory
        slow = [p.get(f"/api/missions/{b}") for _ in range(2)]
        names = {tuple(sorted(_parts(r)[1])) for r in fast + slow}
        assert names == {("cache-control", "content-length", "content-type", "etag")}, names
        for r in fast + slow:
            assert r.headers["cache-control"] == "no-cache"
            assert r.headers["content-type"] == "application/json"
        # Ids and save times differ between the servers; the rest of the answers must not.
        bodies = [
            {k: v for k, v in r.json().items() if k not in ("id", "updated_at")} for r in fast
        ]
        assert bodies == [
            {k: v for k, v in r.json().items() if k not in ("id", "updated_at")} for r in slow
        ]
        health = [_parts(c.get("/api/health")) for c in (client, client, p, p)]
        assert all(h == health[0] for h in health), health


def test_openapi_says_the_polled_reads_may_answer_304(client: httpx.Client) -> None:
    paths = client.get("/openapi.json").json()["paths"]
    for path in ("/api/missions", "/api/missions/{mission_id}"):
        assert "304" in paths[path]["get"]["responses"], path
    assert "304" not in paths["/api/health"]["get"]["responses"]
