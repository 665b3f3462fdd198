"""The vehicle link in the browser: plan, upload to MAVSDK's vehicle side, download back equal;
connect to our simulated rover, start it after confirming, and watch it move on the map."""

from __future__ import annotations

import socket
import subprocess
import sys
from pathlib import Path
from typing import Any

import httpx
import pytest

from tests.link.peers import mavsdk_vehicle

from .conftest import small_mission
from .helpers import open_mission

REPO = Path(__file__).resolve().parents[2]


def _open_run_tab(page: Any, mission_id: str) -> None:
    open_mission(page, mission_id)
    page.keyboard.press("4")
    page.locator("#vehicle-link").wait_for()


@pytest.mark.slow
def test_upload_to_mavsdk_and_download_back_equal(page: Any, api: httpx.Client) -> None:
    mission = small_mission("to the vehicle", 4)
    created = api.post("/api/missions", json=mission).json()
    asked: list[str] = []
    page.on("dialog", lambda d: (asked.append(d.message), d.accept()))
    with mavsdk_vehicle() as vehicle:
        _open_run_tab(page, created["id"])
        page.fill("#link-endpoint", vehicle.endpoint)
        page.click("#btn-link-connect")
        page.wait_for_function(
            "() => document.getElementById('link-status').textContent.startsWith('connected')",
            timeout=20_000,
        )
        page.click("#btn-link-upload")
        page.wait_for_function(
            "() => /Uploaded|failed/.test(document.getElementById('link-result').textContent)",
            timeout=30_000,
        )
        assert "Uploaded: " in page.inner_text("#link-result"), page.inner_text("#link-result")
        page.click("#btn-link-download")
        page.locator("#link-downloaded").wait_for(timeout=30_000)
        new_id = page.get_attribute("#link-downloaded", "data-id")
        page.click("#btn-link-close")
    assert any("Upload the saved mission" in a for a in asked)
    assert any("Download the vehicle's mission" in a for a in asked)
    back = api.get(f"/api/missions/{new_id}").json()["mission"]
    got = [(round(w["lat"], 7), round(w["lon"], 7)) for w in back["routes"][0]["waypoints"]]
    want = [(round(w["lat"], 7), round(w["lon"], 7)) for w in mission["routes"][0]["waypoints"]]
    assert got == want


@pytest.mark.slow
def test_start_the_simulated_rover_after_confirming_and_watch_it_move(
    page: Any, api: httpx.Client
) -> None:
    mission = small_mission("watch me", 3)
    created = api.post("/api/missions", json=mission).json()
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    src = REPO / "missions" / "mod-qe1-road.mission.json"
    rover = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "app.cli",
            "simulate",
            str(src),
            "--quiet",
            "--rate",
            "5",
            "--wait-upload",
            "--mavlink",
            f"udpin:127.0.0.1:{port}",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        cwd=REPO,
    )
    answers = iter([True, False, True, True])  # upload yes; arm: no, then yes; start yes
    asked: list[str] = []

    def on_dialog(d: Any) -> None:
        asked.append(d.message)
        if next(answers, True):
            d.accept()
        else:
            d.dismiss()

    page.on("dialog", on_dialog)
    try:
        _open_run_tab(page, created["id"])
        page.fill("#link-endpoint", f"udpout:127.0.0.1:{port}")
        page.click("#btn-link-connect")
        page.wait_for_function(
            "() => document.getElementById('link-status').textContent.startsWith('connected')",
            timeout=30_000,
        )
        page.locator(".vehicle-icon").wait_for(timeout=10_000)  # at home before it moves
        page.click("#btn-link-upload")
        page.wait_for_function(
            "() => /Uploaded/.test(document.getElementById('link-result').textContent)",
            timeout=30_000,
        )
        page.click("#btn-link-arm")  # dismissed: nothing is sent
        assert "disarmed" in page.inner_text("#link-status")
        page.click("#btn-link-arm")
        page.wait_for_function(
            "() => /ARMED/.test(document.getElementById('link-status').textContent)", timeout=10_000
        )
        page.click("#btn-link-start")
        page.wait_for_function(
            "() => (window.weedApp.vehicle.track?.getLatLngs().length ?? 0) > 20",
            timeout=60_000,
        )
        assert "AUTO" in page.inner_text("#link-status")
        # the waypoint it drives to is ringed on the plan (the open mission is the one it holds)
        ring = page.locator("path.vehicle-current")
        ring.wait_for(timeout=10_000)
        assert ring.get_attribute("data-index") in {"0", "1", "2"}
        # and the status line names it as the map does, beside MAVLink's own item number
        page.wait_for_function(
            r"() => /item \d+\/\d+ \(to waypoint [123]\)/.test("
            "document.getElementById('link-status').textContent)",
            timeout=10_000,
        )
        assert page.locator("path.vehicle-track").count() == 1
        # the Key's swatches are the colours the vehicle is drawn in, not a run's black track
        stroke = page.get_attribute("path.vehicle-track", "stroke")
        swatch = page.evaluate(
            "() => getComputedStyle(document.querySelector('.key.vehicle-track')).backgroundColor"
        )
        assert stroke == "#6a1b9a" and swatch == "rgb(106, 27, 154)", (stroke, swatch)
        assert len(asked) == 4 and "Arm the vehicle" in asked[1] and "Start the mission" in asked[3]
        page.click("#btn-link-close")
    finally:
        rover.kill()
        rover.wait(timeout=10)
