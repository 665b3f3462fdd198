"""Running a mission from the browser: progress, then the track, events and plots on the map."""

from __future__ import annotations

import time
from typing import Any

import httpx
import pytest

from .conftest import small_mission

RUN_TIMEOUT_S = 120.0


def _simulator_available(api: httpx.Client) -> None:
    """Skip (naming why) while the simulator is not merged: its runs fail on import."""
    mission_id = api.post("/api/missions", json=small_mission("probe", 2)).json()["id"]
    run_id = api.post(f"/api/missions/{mission_id}/runs", json={"seed": 1}).json()["id"]
    deadline = time.monotonic() + RUN_TIMEOUT_S
    while time.monotonic() < deadline:
        run = api.get(f"/api/runs/{run_id}").json()
        if run["status"] not in ("queued", "running"):
            break
        time.sleep(0.3)
    error = str(run.get("error") or "")
    if run["status"] == "failed" and ("ImportError" in error or "ModuleNotFoundError" in error):
        pytest.skip(f"simulator not on this branch yet: {error[:160]}")


def test_run_a_mission_and_see_the_track_and_the_plots(page: Any, api: httpx.Client) -> None:
    _simulator_available(api)
    mission = small_mission("run me", 3)
    mission["settings"] = {"perfect_sensing": True, "time_budget_s": 600}
    created = api.post("/api/missions", json=mission).json()
    page.goto(page.url.split("#")[0] + f"#mission={created['id']}")
    page.reload()
    page.wait_for_selector("body.ready")
    page.keyboard.press("4")
    page.fill("#run-seed", "7")
    page.click("#btn-run")
    page.locator("#run-progress").wait_for()
    page.wait_for_function(
        "() => /completed|failed/.test(document.getElementById('run-status').textContent)",
        timeout=RUN_TIMEOUT_S * 1000,
    )
    assert "completed" in page.inner_text("#run-status")
    page.locator("path.run-track").wait_for()
    assert page.locator(".robot-icon").count() == 1
    page.locator("#run-plots .plot[data-plot=speed]").wait_for()
    assert page.locator("#run-plots .plot").count() == 3
    # The slider moves the robot along the track.
    start = page.evaluate("window.weedApp.run.overlay.robot.getLatLng()")
    page.evaluate(
        "() => { const s = document.getElementById('run-slider'); s.value = s.max;"
        " s.dispatchEvent(new Event('input')); }"
    )
    end = page.evaluate("window.weedApp.run.overlay.robot.getLatLng()")
    assert (start["lat"], start["lng"]) != (end["lat"], end["lng"])
    assert "t = " in page.inner_text("#run-time")
    runs = api.get(f"/api/missions/{created['id']}/runs").json()
    assert runs[0]["seed"] == 7 and runs[0]["status"] == "completed"
    assert page.locator(f"#run-list tr[data-run='{runs[0]['id']}']").count() == 1
