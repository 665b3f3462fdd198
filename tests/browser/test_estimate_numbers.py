"""The editor's time estimate uses the robot numbers the mission runs with (its overrides too)."""

from __future__ import annotations

from typing import Any

import httpx

from .conftest import small_mission
from .helpers import open_mission

SLOW_MPS = 0.35  # the mission's own conservative speed; the robot's default is 0.8 m/s


def _seconds(text: str) -> int:
    """Seconds of a duration the editor shows: m:ss or h:mm:ss."""
    total = 0
    for part in text.strip().split(":"):
        total = total * 60 + int(part)
    return total


def _open_checks(page: Any, mission_id: str) -> None:
    open_mission(page, mission_id)
    page.wait_for_function("id => window.weedApp.ui.missionId === id", arg=mission_id)
    page.click('button[data-tab="checks"]')


def _shown_time(page: Any) -> int:
    return _seconds(page.locator("#estimate .est-row .est-time").first.inner_text())


def test_a_speed_override_shows_in_the_editors_own_and_the_servers_estimate(
    page: Any, api: httpx.Client
) -> None:
    mission = small_mission("slow robot", 6)
    mission["settings"] = {"time_budget_s": 3600, "robot": {"conservative_speed_mps": SLOW_MPS}}
    created = api.post("/api/missions", json=mission)
    assert created.status_code == 201, created.text
    ident = created.json()["id"]
    server_s = created.json()["estimate"]["routes"][0]["total_time_s"]
    default = api.post("/api/missions/validate", json={**mission, "settings": {}}).json()
    default_s = default["estimate"]["routes"][0]["total_time_s"]
    assert server_s > 2 * default_s  # the override is what the test is about

    # The server's checks cannot be reached: the editor's own estimate is what is shown.
    page.route("**/api/missions/validate", lambda route: route.abort())
    _open_checks(page, ident)
    page.wait_for_selector("#estimate-source")
    assert abs(_shown_time(page) - server_s) <= 1.5, (page.inner_text("#estimate"), server_s)
    title = page.locator("#route-list select").first.get_attribute("title")
    assert f"conservative {SLOW_MPS} m/s" in title and "maximum 2 m/s" in title, title

    # With the server answering, its per-route estimate is shown, to the second.
    page.unroute("**/api/missions/validate")
    _open_checks(page, ident)
    page.wait_for_function("() => window.weedApp.checks.result?.estimate")
    assert page.locator("#estimate-source").count() == 0
    assert _shown_time(page) == round(server_s), (page.inner_text("#estimate"), server_s)
