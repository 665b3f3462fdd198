"""A waypoint speed the robot cannot drive: the Checks tab says so and the estimate drives 2 m/s.

The robot's maximum is 2 m/s. A 5 m/s waypoint made the editor's estimate drop and the Checks
tab say "No problems or warnings", while the simulator took the time of 2 m/s.
"""

from __future__ import annotations

from typing import Any

import httpx

from .conftest import small_mission
from .test_estimate_numbers import _open_checks, _shown_time


def _fast(name: str, speed: float) -> dict[str, Any]:
    mission = small_mission(name, 4)
    for wp in mission["routes"][0]["waypoints"]:
        wp["lat"] = 51.18 + (wp["lat"] - 51.18) * 10  # legs of about 200 m: speed matters
    mission["routes"][0]["waypoints"][1]["speed_mps"] = speed
    mission["settings"] = {"perfect_sensing": True, "time_budget_s": 3600}
    return mission


def test_a_speed_above_the_maximum_is_a_warning_and_the_estimate_drives_the_maximum(
    page: Any, api: httpx.Client
) -> None:
    created = api.post("/api/missions", json=_fast("too fast", 5.0)).json()
    top_s = api.post("/api/missions/validate", json=_fast("at the top", 2.0)).json()
    top_s = top_s["estimate"]["routes"][0]["total_time_s"]

    # The editor's own estimate (server unreachable) drives 2 m/s, not 5.
    page.route("**/api/missions/validate", lambda route: route.abort())
    _open_checks(page, created["id"])
    page.wait_for_selector("#estimate-source")
    assert abs(_shown_time(page) - top_s) <= 1.5, (page.inner_text("#estimate"), top_s)

    page.unroute("**/api/missions/validate")
    _open_checks(page, created["id"])
    page.wait_for_function("() => window.weedApp.checks.result?.estimate")
    page.wait_for_function(
        "() => /above the robot/.test(document.getElementById('check-list').textContent)"
    )
    checks = page.inner_text("#check-list")
    assert "speed 5 m/s is above the robot's 2 m/s maximum; it drives 2 m/s" in checks, checks
    assert "No problems" not in checks
    assert _shown_time(page) == round(top_s), (page.inner_text("#estimate"), top_s)
