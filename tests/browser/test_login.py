"""Signing in with a browser: a server that requires it, the login page, the cookie, sign-out."""

from __future__ import annotations

import re
import sys
import urllib.parse
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "api"))
from api_server import Server, serving

TOKEN = "browser-team-token-" + "q" * 20


@pytest.fixture(scope="module")
def guarded(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    """A server on loopback that requires sign-in (a token is configured)."""
    yield from serving(tmp_path_factory.mktemp("login") / "data", env={"WEED_AUTH_TOKEN": TOKEN})


@pytest.fixture
def context(browser: Any) -> Iterator[Any]:
    """A fresh browser profile (no cookies)."""
    ctx = browser.new_context(viewport={"width": 1400, "height": 860})
    yield ctx
    ctx.close()


def test_sign_in_use_the_editor_and_sign_out(guarded: Server, context: Any) -> None:
    page = context.new_page()
    errors: list[str] = []
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    page.set_default_timeout(15_000)
    page.goto(guarded.url + "/")
    # Not signed in: the app's page sends the browser to the sign-in page, to come back.
    page.wait_for_url(re.compile(r"/login\.html\?next=%2F$"))
    page.fill("#login-token", "wrong-token-000000000000")
    page.click("#login-submit")
    page.wait_for_selector("#login-error:not([hidden])")
    assert "not valid" in page.inner_text("#login-error")

    page.fill("#login-token", TOKEN)
    page.click("#login-submit")
    page.wait_for_url(guarded.url + "/")
    page.wait_for_selector("body.ready")
    # The editor works signed in: the example missions came from the (guarded) API.
    page.click("button[data-tab=files]")
    page.wait_for_selector("#mission-list tr[data-id]")
    cookie = next(c for c in context.cookies() if c["name"] == "weed_session")
    assert cookie["httpOnly"] and cookie["sameSite"] == "Strict"
    # Page scripts cannot read the session (HttpOnly).
    assert "weed_session" not in page.evaluate("document.cookie")
    with httpx.Client(base_url=guarded.url, cookies={"weed_session": cookie["value"]}) as c:
        assert c.get("/api/missions").status_code == 200

    signout = page.locator("#btn-signout")
    assert signout.is_visible()
    signout.click()
    page.wait_for_url(re.compile(r"/login\.html"))
    # The session that was signed out no longer opens anything, even replayed by hand.
    with httpx.Client(base_url=guarded.url, cookies={"weed_session": cookie["value"]}) as c:
        assert c.get("/api/missions").status_code == 401
    assert not errors, errors


def test_an_expired_session_sends_the_ui_back_to_sign_in(guarded: Server, context: Any) -> None:
    page = context.new_page()
    page.set_default_timeout(15_000)
    page.goto(guarded.url + "/login.html?next=%2F%3Ftab%3Druns")
    page.fill("#login-token", TOKEN)
    page.click("#login-submit")
    page.wait_for_url(guarded.url + "/?tab=runs")
    page.wait_for_selector("body.ready")
    # The cookie goes (expired, or signed out in another tab): the next API call is a 401,
    # and api.js takes the browser to the sign-in page, to come back here afterwards.
    here = page.evaluate("location.pathname + location.search + location.hash")
    context.clear_cookies()
    # Started, not awaited: the page navigates away while the call's promise settles, and an
    # awaited evaluate would race that navigation ("execution context was destroyed").
    page.evaluate(
        "() => { import('/js/api.js').then((m) => m.api.listMissions()).catch(() => null); }"
    )
    page.wait_for_url(f"{guarded.url}/login.html?next={urllib.parse.quote(here, safe='')}")
    page.fill("#login-token", TOKEN)
    page.click("#login-submit")
    page.wait_for_url(guarded.url + here)
    page.wait_for_selector("body.ready")


def test_the_login_page_does_not_redirect_off_site(guarded: Server, context: Any) -> None:
    page = context.new_page()
    page.set_default_timeout(15_000)
    page.goto(guarded.url + "/login.html?next=//evil.example/")
    page.fill("#login-token", TOKEN)
    page.click("#login-submit")
    page.wait_for_url(guarded.url + "/")


def test_the_3d_replay_opens_after_sign_in_through_the_app(
    guarded: Server, context: Any, tmp_path: Path
) -> None:
    from runlog_util import write_synthetic

    log = tmp_path / "robot.mcap"
    write_synthetic(log, duration_s=20.0)
    with guarded.client(headers={"Authorization": f"Bearer {TOKEN}"}) as c:
        r = c.post("/api/runs/import", files={"file": ("robot.mcap", log.read_bytes())})
        assert r.status_code == 201, r.text
        url = c.get(f"/api/runs/{r.json()['id']}/replay").json()["url"]
    page = context.new_page()
    page.set_default_timeout(30_000)
    sockets: list[Any] = []
    received: list[int] = []
    page.on(
        "websocket",
        lambda ws: (sockets.append(ws), ws.on("framereceived", lambda f: received.append(len(f)))),
    )
    page.goto(guarded.url + url)
    page.wait_for_url(re.compile(r"/login\.html\?next="))
    page.fill("#login-token", TOKEN)
    page.click("#login-submit")
    page.wait_for_url(guarded.url + url)
    # viser's page opened its websocket on the app's port, and the run's scene streams in.
    for _ in range(120):  # up to 30 s: SwiftShader and a busy machine
        if sum(received) >= 10_000:
            break
        page.wait_for_timeout(250)
    assert [ws.url for ws in sockets][:1] == [guarded.url.replace("http", "ws") + url.rstrip("/")]
    assert sum(received) >= 10_000, f"only {sum(received)} bytes of scene arrived"
