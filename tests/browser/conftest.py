"""Browser test set-up: the real app (`weed serve`) on a free port, driven by Chromium.

Set WEED_UI_BASE_URL to point the tests at an already running server instead.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest

from tests.browser_flags import CHROMIUM, CHROMIUM_ARGS

REPO = Path(__file__).resolve().parents[2]
SERVER_START_TIMEOUT_S = 30.0
FIXTURES = Path(__file__).parent / "fixtures"


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Mark every test in this folder as a browser test."""
    for item in items:
        if "tests/browser" in str(item.fspath):
            item.add_marker(pytest.mark.browser)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture(scope="session")
def base_url(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """Start `weed serve` with a fresh data folder and yield its URL."""
    external = os.environ.get("WEED_UI_BASE_URL")
    if external:
        yield external.rstrip("/")
        return
    if not (REPO / "node_modules" / "leaflet" / "dist" / "leaflet.js").exists():
        pytest.fail("node_modules missing: run `make install` (npm ci) before the browser tests")
    data = tmp_path_factory.mktemp("weed-data")
    port = _free_port()
    log = open(data / "server.log", "w")  # noqa: SIM115 - closed after the server stops
    # The 3D replay gets its own free port so parallel servers on this machine do not collide.
    env = {**os.environ, "WEED_REPLAY_PORT": str(_free_port()), "WEED_WORKERS": "2"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "app.cli", "serve", "--data", str(data), "--port", str(port)],
        cwd=REPO,
        env=env,
        stdout=log,
        stderr=subprocess.STDOUT,
    )
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + SERVER_START_TIMEOUT_S
    while True:
        try:
            if httpx.get(f"{url}/api/health", timeout=1.0).status_code == 200:
                break
        except httpx.HTTPError:
            pass
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            log.close()
            pytest.fail(f"weed serve did not start: {(data / 'server.log').read_text()[-2000:]}")
        time.sleep(0.2)
    yield url
    proc.terminate()
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
    log.close()


@pytest.fixture(scope="session")
def browser(playwright_driver: Any) -> Iterator[Any]:
    """One Chromium for the whole session (Debian's, installed by ensure-chromium.sh)."""
    chromium = playwright_driver.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
    yield chromium
    chromium.close()


DUPLICATE_IDS = """() => { const n = {};
    document.querySelectorAll("[id]").forEach((e) => { n[e.id] = (n[e.id] || 0) + 1; });
    return Object.keys(n).filter((id) => n[id] > 1); }"""


@pytest.fixture
def page(browser: Any, base_url: str) -> Iterator[Any]:
    """A fresh page on the app; fails the test on any uncaught script error."""
    context = browser.new_context(viewport={"width": 1400, "height": 860}, accept_downloads=True)
    pg = context.new_page()
    errors: list[str] = []
    pg.on("pageerror", lambda exc: errors.append(str(exc)))
    pg.set_default_timeout(10_000)
    pg.goto(base_url + "/")
    pg.wait_for_selector("body.ready")
    yield pg
    # Two elements of one id: a selector or a label finds the wrong one (the plan's candidates
    # count and its table shared "plan-candidates").
    same_id = [] if pg.is_closed() else pg.evaluate(DUPLICATE_IDS)
    context.close()
    assert not errors, f"script errors in the page: {errors}"
    assert not same_id, f"ids used by more than one element: {same_id}"


@pytest.fixture
def api(base_url: str) -> Iterator[httpx.Client]:
    """An HTTP client on the same server, for set-up and for checking what the UI saved."""
    with httpx.Client(base_url=base_url, timeout=30.0) as client:
        yield client


def small_mission(name: str, n: int = 3) -> dict[str, Any]:
    """A valid mission with n waypoints about 20 m apart near Copehill Down."""
    lat0, lon0 = 51.18, -2.03
    waypoints = [{"lat": lat0 + 0.00018 * i, "lon": lon0 + 0.0001 * i} for i in range(n)]
    return {
        "format": "weed-mission",
        "version": 1,
        "name": name,
        "origin": {"lat": lat0, "lon": lon0},
        "routes": [{"id": "primary", "name": "Primary", "waypoints": waypoints}],
    }
