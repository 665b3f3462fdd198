"""A ROS 2 bag uploaded in the Run tab: its track on the map and its plan comparison."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import httpx

from tests.api.api_wait import start_run, wait_run
from tests.rosbag_util import drive_messages, drive_mission, write_rosbag2, zip_folder

from .helpers import open_mission


def test_upload_a_rosbag2_zip_and_see_its_track_and_plan_comparison(
    page: Any, api: httpx.Client, tmp_path: Path
) -> None:
    created = api.post("/api/missions", json=drive_mission()).json()
    open_mission(page, created["id"])
    bag = zip_folder(write_rosbag2(tmp_path / "field_run", drive_messages()), tmp_path / "run.zip")
    page.keyboard.press("4")
    page.fill("#run-upload-topics", "gps=/gps/fix pose=/odom")
    page.set_input_files("#run-upload", str(bag))
    page.locator("path.run-track").wait_for()
    assert "imported" in page.inner_text("#run-summary")
    panel = page.locator("#run-compare")
    panel.locator("table.compare-legs").wait_for()
    text = panel.inner_text()
    assert "primary · 3/3 (reached within 3 m on the logged track)" in text and "max 0.00 m" in text
    legs = panel.locator("table.compare-legs tbody tr")
    assert legs.count() == 2
    # 3 m arrival radius: waypoint 1 at 27 s, waypoint 2 30 s later (to the 0.1 s of the odometry)
    assert re.search(r"\t(27\.[01]) s\t", legs.nth(0).inner_text())
    assert re.search(r"\t(29\.9|30\.[01]) s\t", legs.nth(1).inner_text())
    run = page.evaluate("window.weedApp.run.current")
    assert run["source"] == "rosbag2-sqlite" and run["mission_id"] == created["id"]
    # the camera's pictures on the map where they were taken, loaded, and larger in a popup
    thumbs = page.locator(".run-thumb-icon img.run-thumb")
    thumbs.first.wait_for()
    assert thumbs.count() == 6
    page.wait_for_function(
        "() => [...document.querySelectorAll('img.run-thumb')].every(i => i.naturalWidth === 64)"
    )
    page.locator(".run-thumb-icon").nth(2).click()
    popup = page.locator(".run-thumb-popup")
    popup.wait_for()
    assert "t = 25.0 s" in popup.inner_text()
    page.wait_for_function(
        "() => document.querySelector('.run-thumb-popup img').naturalWidth === 64"
    )
    assert "t = 25.0 s" in page.inner_text("#run-time")  # the slider moved to the picture


def test_a_bag_with_a_wrong_topic_choice_is_refused_naming_the_topic(
    page: Any, tmp_path: Path
) -> None:
    bag = zip_folder(write_rosbag2(tmp_path / "b", drive_messages()), tmp_path / "b.zip")
    page.keyboard.press("4")
    page.fill("#run-upload-topics", "gps=/odom")
    page.set_input_files("#run-upload", str(bag))
    box = page.locator("#run-summary .error-box")
    box.wait_for()
    text = box.inner_text()
    assert "b.zip" in text and "'/odom' for gps is nav_msgs/msg/Odometry" in text


def test_a_real_run_beside_its_simulation_on_the_map(
    page: Any, api: httpx.Client, tmp_path: Path
) -> None:
    created = api.post("/api/missions", json=drive_mission()).json()
    bag = zip_folder(write_rosbag2(tmp_path / "real", drive_messages()), tmp_path / "real.zip")
    with bag.open("rb") as f:
        real = api.post(
            "/api/runs/import", files={"file": ("real.zip", f)}, data={"mission_id": created["id"]}
        ).json()
    sim = wait_run(api, start_run(api, created["id"], seed=2))
    open_mission(page, created["id"])
    page.keyboard.press("4")
    # Opening a mission shows its latest run (the simulation): let that land first, or it can
    # replace the imported run opened below.
    page.locator("#compare-with").wait_for()
    page.evaluate(f"window.weedApp.run.open({real['id']!r})")
    page.wait_for_selector(f"#compare-with option[value='{sim['id']}']", state="attached")
    page.select_option("#compare-with", sim["id"])
    page.locator("#compare-divergence").wait_for()
    assert "Distance from the other run's track" in page.inner_text("#compare-divergence")
    assert page.locator("#run-compare .compare-side .compare-run").count() == 2
    page.locator("path.compare-other-track").wait_for()  # the simulation's track, dashed
