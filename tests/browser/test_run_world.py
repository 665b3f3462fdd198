"""A campaign run's own world on the 2D map (issue 21, item 11), in a real Chromium: the random
obstacles the 3D replay shows are drawn on the map too, so a failed run's cause is seen there."""

from __future__ import annotations

from typing import Any

import httpx

from tests.api.api_wait import wait_campaign, wait_run

from .conftest import small_mission
from .helpers import open_mission

TIMEOUT_S = 180.0


def test_replayed_campaign_run_shows_its_random_obstacles_on_the_map(
    page: Any, api: httpx.Client
) -> None:
    mission = small_mission("random world", 3)
    mission["settings"] = {"perfect_sensing": True, "time_budget_s": 600}
    created = api.post("/api/missions", json=mission).json()
    camp = api.post(
        f"/api/missions/{created['id']}/campaigns",
        json={"runs": 1, "seed": 3, "vary": ["world.unknown_obstacles=6"]},
    )
    assert camp.status_code == 202, camp.text
    wait_campaign(api, camp.json()["id"], timeout_s=TIMEOUT_S)
    replay = api.post(f"/api/campaigns/{camp.json()['id']}/runs/0/replay")
    assert replay.status_code in (200, 201, 202), replay.text
    run_id = replay.json()["id"]
    wait_run(api, run_id, timeout_s=TIMEOUT_S)
    trajectory = api.get(f"/api/runs/{run_id}/trajectory").json()
    world = [f for f in trajectory["features"] if f["properties"]["role"] == "world_obstacle"]
    assert len(world) == 6, [f["properties"] for f in trajectory["features"]]
    # The mission under edit has none of them: the Run tab draws each.
    open_mission(page, created["id"])
    page.keyboard.press("4")
    page.locator(f"#run-list tr[data-run='{run_id}'] a").click()
    page.locator("path.run-track").wait_for()
    page.wait_for_function("() => window.weedApp.run.overlay.worldItems === 6")
    assert page.locator("path.run-world").count() == 6
    assert page.evaluate("window.weedApp.history.mission.world.obstacles.length") == 0
