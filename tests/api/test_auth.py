"""Access control through a real ``weed serve``: tokens, roles, the sign-in cookie, CSRF, Host.

The server here binds loopback with both tokens configured, which turns access control on
exactly as a non-loopback bind does (tests/api/test_auth_deploy.py binds 0.0.0.0).
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
import websockets.sync.client
from api_samples import small_mission
from api_server import Server, start_server
from websockets.exceptions import InvalidStatus

PLANNER = "planner-token-" + "x" * 24
VIEWER = "viewer-token-" + "y" * 24


@pytest.fixture(scope="module")
def guarded(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    """A server that requires sign-in, with a planner and a read-only token."""
    srv = start_server(
        tmp_path_factory.mktemp("auth") / "data",
        env={"WEED_AUTH_TOKEN": PLANNER, "WEED_READ_TOKEN": VIEWER, "WEED_LOAD_EXAMPLES": "false"},
    )
    yield srv
    srv.stop()


def bearer(token: str) -> dict[str, str]:
    """The header an API client sends."""
    return {"Authorization": f"Bearer {token}"}


@contextlib.contextmanager
def sign_in(srv: Server, token: str = PLANNER) -> Iterator[httpx.Client]:
    """A client that signed in the way the login page does, holding the session cookie."""
    with srv.client(headers={"Origin": srv.url}) as c:
        r = c.post("/api/auth/login", json={"token": token})
        assert r.status_code == 200, r.text
        yield c


def assert_error(r: httpx.Response, status: int, words: str) -> None:
    """The response is ``status`` with the one error shape and a message saying ``words``."""
    assert r.status_code == status, r.text
    detail = r.json()["detail"]
    assert isinstance(detail, dict) and words in detail["message"], detail


def test_without_a_credential_the_api_answers_401_with_the_error_shape(guarded: Server) -> None:
    with guarded.client() as c:
        for path in ("/api/missions", "/api/config", "/api/runs/x/log.mcap", "/openapi.json"):
            r = c.get(path)
            assert_error(r, 401, "sign in required")
            assert r.headers["www-authenticate"].startswith("Bearer")
        assert_error(c.post("/api/missions", json=small_mission()), 401, "sign in required")
        # The health check (the container's probe) stays open; it tells nothing stored.
        assert c.get("/api/health").status_code == 200


def test_a_wrong_or_malformed_token_is_refused(guarded: Server) -> None:
    with guarded.client() as c:
        assert_error(c.get("/api/missions", headers=bearer(PLANNER + "z")), 401, "not valid")
        assert_error(c.get("/api/missions", headers=bearer(PLANNER[:-1])), 401, "not valid")
        r = c.get("/api/missions", headers={"Authorization": f"Basic {PLANNER}"})
        assert_error(r, 401, "Bearer TOKEN")


def test_the_planner_token_can_read_and_write(guarded: Server) -> None:
    with guarded.client(headers=bearer(PLANNER)) as c:
        r = c.post("/api/missions", json=small_mission("by token"))
        assert r.status_code == 201, r.text
        ident = r.json()["id"]
        # The cached fast path (app.hotreads) answers this one; it is behind the guard too.
        assert c.get(f"/api/missions/{ident}").status_code == 200
    with guarded.client() as anonymous:
        assert_error(anonymous.get(f"/api/missions/{ident}"), 401, "sign in")
        assert_error(anonymous.get("/api/missions"), 401, "sign in")


def test_a_read_only_token_can_get_but_not_change_anything(guarded: Server) -> None:
    with guarded.client(headers=bearer(PLANNER)) as c:
        ident = c.post("/api/missions", json=small_mission("read me")).json()["id"]
    with guarded.client(headers=bearer(VIEWER)) as c:
        assert c.get("/api/missions").status_code == 200
        assert c.head("/js/main.js").status_code == 200  # static files answer HEAD
        assert c.get(f"/api/missions/{ident}").json()["mission"]["name"] == "read me"
        assert_error(c.post("/api/missions", json=small_mission()), 403, "read-only")
        assert_error(c.delete(f"/api/missions/{ident}"), 403, "read-only")
        assert_error(c.post(f"/api/missions/{ident}/runs", json={"seed": 1}), 403, "read-only")
    with guarded.client(headers=bearer(PLANNER)) as c:
        assert c.get(f"/api/missions/{ident}").status_code == 200  # nothing was lost


def test_cookie_sign_in_then_sign_out(guarded: Server) -> None:
    with sign_in(guarded) as c:
        cookie = next(x for x in c.cookies.jar if x.name == "weed_session")
        assert cookie.has_nonstandard_attr("HttpOnly")
        raw = c.post("/api/auth/login", json={"token": PLANNER}).headers["set-cookie"]
        assert "httponly" in raw.lower() and "samesite=strict" in raw.lower()
        assert "max-age=" in raw.lower()
        assert c.get("/api/missions").status_code == 200
        assert c.get("/api/auth/session").json() == {"auth_required": True, "role": "planner"}
        assert c.post("/api/missions", json=small_mission("by cookie")).status_code == 201
        value = c.cookies["weed_session"]  # the latest sign-in
        assert c.post("/api/auth/logout").json() == {"signed_out": True}
    # The old cookie value, replayed after sign-out, no longer works.
    with guarded.client(cookies={"weed_session": value}) as c:
        assert_error(c.get("/api/missions"), 401, "sign in again")


def test_a_forged_or_altered_cookie_is_refused(guarded: Server) -> None:
    with sign_in(guarded, VIEWER) as c:
        value = c.cookies["weed_session"]
    role_swapped = value.replace(".viewer.", ".planner.")
    later = value.split(".")
    later[2] = str(int(later[2]) + 10**6)
    for forged in (role_swapped, ".".join(later), "v1.planner.9999999999.abc.def"):
        with guarded.client(cookies={"weed_session": forged}) as c:
            assert_error(c.get("/api/missions"), 401, "sign in again")


def test_a_wrong_sign_in_is_a_401_naming_the_token_field(guarded: Server) -> None:
    with guarded.client(headers={"Origin": guarded.url}) as c:
        r = c.post("/api/auth/login", json={"token": "not-the-token"})
        assert_error(r, 401, "not valid")
        assert r.json()["detail"]["problems"][0]["field"] == "token"
        assert "set-cookie" not in r.headers


def test_a_browser_opening_a_page_is_sent_to_the_login_page(guarded: Server) -> None:
    with guarded.client(headers={"Accept": "text/html"}) as c:
        r = c.get("/?tab=runs")
        assert r.status_code == 303
        assert r.headers["location"] == "/login.html?next=%2F%3Ftab%3Druns"
        page = c.get("/login.html")
        assert page.status_code == 200 and 'id="login-form"' in page.text
    with sign_in(guarded) as c:
        assert "js/main.js" in c.get("/", headers={"Accept": "text/html"}).text


def test_cross_site_posts_are_refused_and_store_nothing(guarded: Server) -> None:
    with sign_in(guarded) as c:
        before = len(c.get("/api/missions").json())
        mission_file = ("m.json", _mission_json(), "application/json")
        evil = {"Origin": "https://evil.example"}
        # What a form on another site posting here would send: the victim's cookie rides along
        # (SameSite aside), with that site's Origin.
        r = c.post("/api/missions/import", files={"file": mission_file}, headers=evil)
        assert_error(r, 403, "cross-origin")
        r = c.post("/api/missions", json=small_mission("csrf"), headers={"Origin": "null"})
        assert_error(r, 403, "cross-origin")
        # A browser that sends no Origin still says where the request came from.
        with guarded.client(headers={"Sec-Fetch-Site": "cross-site", **bearer(PLANNER)}) as b:
            assert_error(b.post("/api/missions", json=small_mission("csrf")), 403, "cross-site")
        assert len(c.get("/api/missions").json()) == before
        # The same import from the app's own page goes through.
        r = c.post("/api/missions/import", files={"file": mission_file})
        assert r.status_code in (200, 201), r.text


def test_a_cookie_request_without_origin_is_refused_but_a_bearer_one_passes(
    guarded: Server,
) -> None:
    with sign_in(guarded) as c:
        cookies = dict(c.cookies)
    with guarded.client(cookies=cookies) as c:
        assert_error(c.post("/api/missions", json=small_mission()), 403, "Origin")
    with guarded.client(headers=bearer(PLANNER)) as c:
        assert c.post("/api/missions", json=small_mission("script")).status_code == 201


def test_an_unknown_host_is_refused_before_anything_else(guarded: Server) -> None:
    with guarded.client(headers=bearer(PLANNER)) as c:
        for path in ("/api/health", "/api/missions", "/", "/api/auth/login"):
            r = c.get(path, headers={"Host": "rebind.attacker.example"})
            assert_error(r, 421, "rebind.attacker.example")
        assert c.get("/api/missions", headers={"Host": "localhost"}).status_code == 200


def test_failed_sign_ins_are_rate_limited(tmp_path: Path) -> None:
    srv = start_server(tmp_path / "data", env={"WEED_AUTH_TOKEN": PLANNER})
    try:
        with srv.client(headers={"Origin": srv.url}) as c:
            codes = [
                c.post("/api/auth/login", json={"token": f"guess{i}"}).status_code
                for i in range(12)
            ]
            assert codes[:10] == [401] * 10 and codes[10:] == [429, 429]
            r = c.post("/api/auth/login", json={"token": "guess12"})
            assert_error(r, 429, "too many failed sign-ins")
            assert int(r.headers["retry-after"]) > 0
            # The right token still signs in: the throttle never locks the team out.
            assert c.post("/api/auth/login", json={"token": PLANNER}).status_code == 200
    finally:
        srv.stop()


def _mission_json() -> bytes:
    import json

    return json.dumps(small_mission("imported")).encode()


def test_the_replay_is_behind_the_sign_in_page_and_websocket(
    guarded: Server, tmp_path: Path
) -> None:
    from runlog_util import write_synthetic

    path = tmp_path / "robot.mcap"
    write_synthetic(path, duration_s=20.0)
    with guarded.client(headers=bearer(PLANNER)) as c:
        r = c.post("/api/runs/import", files={"file": ("robot.mcap", path.read_bytes())})
        assert r.status_code == 201, r.text
        run_id = r.json()["id"]
        url = c.get(f"/api/runs/{run_id}/replay").json()["url"]
        # The UI's link template goes through the app too: viser's own port is loopback-only.
        assert c.get("/api/config").json()["replay_url"] == "/api/runs/{run_id}/replay"
        nav = c.get(f"/api/runs/{run_id}/replay", headers={"Accept": "text/html"})
        assert nav.status_code == 307 and nav.headers["location"] == url
    # A path on the app itself (no WEED_PUBLIC_URL here): built from configuration only.
    assert url == f"/replay/run/{run_id}/"
    with guarded.client() as anonymous:
        assert_error(anonymous.get(url), 401, "sign in")
        assert_error(anonymous.get(f"/api/runs/{run_id}/replay"), 401, "sign in")
    ws_url = guarded.url.replace("http://", "ws://") + url.rstrip("/")
    with pytest.raises(InvalidStatus) as refused:
        websockets.sync.client.connect(ws_url, origin=guarded.url, open_timeout=10)  # type: ignore[arg-type]
    assert refused.value.response.status_code == 403
    with sign_in(guarded) as c:
        page = c.get(url)
        assert page.status_code == 200 and "viser" in page.text.lower()
        cookie = f"weed_session={c.cookies['weed_session']}"
    # Signed in but from another site's page: cross-site websocket hijacking is refused.
    with pytest.raises(InvalidStatus):
        _replay_socket(ws_url, cookie, "https://evil.example")
    seen = _scene_names(_replay_socket(ws_url, cookie, guarded.url))
    assert "/run/track" in seen


def test_run_reads_streams_and_downloads_need_the_sign_in(guarded: Server, tmp_path: Path) -> None:
    from runlog_util import write_synthetic

    path = tmp_path / "robot.mcap"
    write_synthetic(path, duration_s=10.0)
    with guarded.client(headers=bearer(VIEWER)) as viewer:
        r = viewer.post("/api/runs/import", files={"file": ("robot.mcap", path.read_bytes())})
        assert_error(r, 403, "read-only")
    with guarded.client(headers=bearer(PLANNER)) as c:
        r = c.post("/api/runs/import", files={"file": ("robot.mcap", path.read_bytes())})
        assert r.status_code == 201, r.text
        run_id = r.json()["id"]
    paths = [
        f"/api/runs/{run_id}",
        f"/api/runs/{run_id}/stream",
        f"/api/runs/{run_id}/log.mcap",
        f"/api/runs/{run_id}/trajectory",
        f"/api/runs/{run_id}/replay.html",
    ]
    with guarded.client() as anonymous:
        for p in paths:
            assert_error(anonymous.get(p), 401, "sign in")
    with guarded.client(headers=bearer(VIEWER)) as viewer:
        log = viewer.get(f"/api/runs/{run_id}/log.mcap")
        assert log.status_code == 200 and log.content == path.read_bytes()
        with viewer.stream("GET", f"/api/runs/{run_id}/stream") as events:
            assert events.status_code == 200
            assert events.headers["content-type"].startswith("text/event-stream")


def _replay_socket(url: str, cookie: str, origin: str) -> Any:
    import viser

    return websockets.sync.client.connect(
        url,
        origin=origin,  # type: ignore[arg-type]
        additional_headers={"Cookie": cookie},
        subprotocols=[f"viser-v{viser.__version__}"],  # type: ignore[list-item]
        max_size=None,
        open_timeout=10,
    )


def _scene_names(ws: Any) -> set[str]:
    """Scene node names the relayed viser server sent (until the run's track arrives)."""
    import msgspec
    import zstandard
    from viser import _messages

    # The camera message a browser sends first: viser sets a client up only after it.
    hello = _messages.ViewerCameraMessage(
        wxyz=(1.0, 0.0, 0.0, 0.0),
        position=(0.0, -10.0, 10.0),
        fov=1.0,
        near=0.01,
        far=1000.0,
        image_height=720,
        image_width=1280,
        look_at=(0.0, 0.0, 0.0),
        up_direction=(0.0, 0.0, 1.0),
    )
    ws.send(msgspec.msgpack.encode(hello.as_serializable_dict()))
    names: set[str] = set()
    deadline = time.monotonic() + 20
    try:
        while "/run/track" not in names and time.monotonic() < deadline:
            raw = ws.recv(timeout=max(0.1, deadline - time.monotonic()))
            if not isinstance(raw, bytes):
                continue
            # viser 1.x frame: [u64 msgpack size][u64 compressed size][zstd msgpack][arrays]
            size = int.from_bytes(raw[0:8], "little")
            compressed = int.from_bytes(raw[8:16], "little")
            meta = zstandard.ZstdDecompressor().decompress(raw[16 : 16 + compressed], size)
            for m in msgspec.msgpack.decode(meta).get("messages", ()):
                if isinstance(m.get("name"), str):
                    names.add(m["name"])
    except TimeoutError:
        pass
    finally:
        ws.close()
    return names


def test_on_loopback_without_a_token_cross_site_writes_and_foreign_hosts_still_fail(
    client: httpx.Client,
) -> None:
    # The quick start's server: no sign-in, but a page on another site (or a rebound DNS
    # name) must not reach it from the user's browser.
    before = len(client.get("/api/missions").json())
    ident = client.post("/api/missions", json=small_mission("mine")).json()["id"]  # a script
    evil = {"Origin": "http://evil.example"}
    mission_file = ("m.json", _mission_json(), "application/json")
    r = client.post("/api/missions/import", files={"file": mission_file}, headers=evil)
    assert_error(r, 403, "cross-origin")
    assert_error(client.post(f"/api/missions/{ident}/runs", json={}, headers=evil), 403, "Origin")
    form = {"Sec-Fetch-Site": "cross-site", "Content-Type": "application/x-www-form-urlencoded"}
    r = client.post("/api/missions/import", content=b"file=x", headers=form)
    assert_error(r, 403, "cross-site")
    assert_error(client.get("/api/missions", headers={"Host": "evil.example"}), 421, "evil")
    assert len(client.get("/api/missions").json()) == before + 1
    assert client.get(f"/api/missions/{ident}/runs").json() == []
    assert client.get("/api/auth/session").json() == {"auth_required": False, "role": "planner"}


def test_openapi_declares_the_credentials_and_the_guards_answers(guarded: Server) -> None:
    with guarded.client(headers=bearer(VIEWER)) as c:
        doc = c.get("/openapi.json").json()
    schemes = doc["components"]["securitySchemes"]
    assert schemes["bearerToken"] == {**schemes["bearerToken"], "type": "http", "scheme": "bearer"}
    assert (schemes["sessionCookie"]["in"], schemes["sessionCookie"]["name"]) == (
        "cookie",
        "weed_session",
    )
    error = "#/components/schemas/ErrorBody"
    for path, item in doc["paths"].items():
        for method, op in item.items():
            codes = op["responses"]
            assert codes["421"]["content"]["application/json"]["schema"]["$ref"] == error
            assert ("403" in codes) == (method not in ("get", "head")), (method, path)
            if path in ("/api/health", "/api/auth/login", "/api/auth/logout", "/api/auth/session"):
                assert op["security"] == [], path
                # Open: only sign-in itself answers 401, for a token that is not valid.
                assert ("401" in codes) == (path == "/api/auth/login"), path
            else:
                # Access control is on here: a credential is required, not optional ({}).
                assert op["security"] == [{"bearerToken": []}, {"sessionCookie": []}], path
                assert "401" in codes, (method, path)
    login = doc["paths"]["/api/auth/login"]["post"]["responses"]
    assert {"401", "429"} <= set(login)
    # What the document declares is what the guard does.
    with guarded.client() as c:
        assert_error(c.get("/api/places", params={"q": "51 N 7 E"}), 401, "sign in required")
        assert c.get("/api/health", headers={"Host": "evil.example"}).status_code == 421
