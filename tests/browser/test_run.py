"""Running a mission from the browser: progress, then the track, events and plots on the map."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import httpx

from .conftest import small_mission
from .helpers import open_mission

RUN_TIMEOUT_S = 120.0


def test_run_a_mission_and_see_the_track_and_the_plots(page: Any, api: httpx.Client) -> None:
    mission = small_mission("run me", 3)
    mission["settings"] = {"perfect_sensing": True, "time_budget_s": 600}
    created = api.post("/api/missions", json=mission).json()
    open_mission(page, created["id"])
    page.keyboard.press("4")
    page.fill("#run-seed", "7")
    page.click("#btn-run")
    page.locator("#run-progress").wait_for()
    page.wait_for_function(
        "() => /completed|failed/.test(document.getElementById('run-status').textContent)",
        timeout=RUN_TIMEOUT_S * 1000,
    )
    assert "completed" in page.inner_text("#run-status")
    # open ground: the summary has no clearance, and says so in words ("— m" looked broken)
    clearance = page.locator("#run-summary tr", has_text="closest to an obstacle").locator("td")
    assert clearance.inner_text() == "none came near"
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
    page.evaluate(
        "() => { const s = document.getElementById('run-slider'); s.value = 0;"
        " s.dispatchEvent(new Event('input')); }"
    )
    page.click("#btn-play")
    page.wait_for_function("() => Number(document.getElementById('run-slider').value) > 0")
    page.click("#btn-play")  # pause
    runs = api.get(f"/api/missions/{created['id']}/runs").json()
    assert runs[0]["seed"] == 7 and runs[0]["status"] == "completed"
    assert page.locator(f"#run-list tr[data-run='{runs[0]['id']}']").count() == 1


def test_upload_an_mcap_log_and_open_its_3d_replay(
    page: Any, api: httpx.Client, tmp_path: Path
) -> None:
    mission_file = tmp_path / "walk.json"
    mission_file.write_text(json.dumps(small_mission("walk", 2)))
    log = tmp_path / "walk.mcap"
    cmd = [sys.executable, "-m", "app.cli", "simulate", str(mission_file), "--out", str(log)]
    subprocess.run(
        [*cmd, "--seed", "3", "--quiet"],
        check=True,
        timeout=RUN_TIMEOUT_S,
    )
    page.keyboard.press("4")
    page.set_input_files("#run-upload", str(log))
    page.locator("path.run-track").wait_for()
    assert "imported" in page.inner_text("#run-summary")
    assert page.locator(".robot-icon").count() == 1
    with page.context.expect_page() as info:
        page.click("#btn-replay")
    replay = info.value
    replay.wait_for_url(lambda url: url.startswith("http:"), wait_until="commit", timeout=30_000)
    assert replay.url.startswith("http://127.0.0.1:")
    assert "/api/" not in replay.url and "websocket=" in replay.url  # viser, opened on this run
    run_id = page.evaluate("window.weedApp.run.current.id")
    assert run_id in replay.url
    replay.close()


def test_a_broken_mcap_log_is_refused_with_its_name(page: Any, tmp_path: Path) -> None:
    bad = tmp_path / "broken.mcap"
    bad.write_bytes(b"\x89MCAP0\r\n" + b"not really a log" * 10)
    page.keyboard.press("4")
    page.set_input_files("#run-upload", str(bad))
    box = page.locator("#run-summary .error-box")
    box.wait_for()
    assert "broken.mcap" in box.inner_text()


def test_cancel_a_running_simulation(page: Any, api: httpx.Client) -> None:
    # A long straight route: minutes of simulated time, so there is time to cancel it.
    mission = small_mission("long walk", 2)
    mission["routes"][0]["waypoints"][1] = {"lat": 51.19, "lon": -2.03}
    created = api.post("/api/missions", json=mission).json()
    open_mission(page, created["id"])
    page.keyboard.press("4")
    page.click("#btn-run")
    page.wait_for_function(
        "() => /running/.test(document.getElementById('run-status').textContent)",
        timeout=RUN_TIMEOUT_S * 1000,
    )
    page.click("#btn-cancel-run")
    page.wait_for_function(
        "() => /cancel/.test(document.getElementById('run-status').textContent)",
        timeout=RUN_TIMEOUT_S * 1000,
    )
    assert page.locator("#btn-cancel-run").is_hidden()
    runs = api.get(f"/api/missions/{created['id']}/runs").json()
    assert runs[0]["status"].startswith("cancel")
