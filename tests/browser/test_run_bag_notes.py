"""A Humble bag uploaded in the Run tab: the summary says which typestore decoded it and why."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from tests.rosbag_util import as_humble_sqlite, drive_messages, write_rosbag2, zip_folder


def test_the_run_summary_shows_the_typestore_and_the_import_notes(
    page: Any, tmp_path: Path
) -> None:
    bag = as_humble_sqlite(write_rosbag2(tmp_path / "humble", drive_messages()))
    page.keyboard.press("4")
    page.set_input_files("#run-upload", str(zip_folder(bag, tmp_path / "humble.zip")))
    page.locator("path.run-track").wait_for()
    summary = page.locator("#run-summary")
    summary.get_by_text("import notes").wait_for()
    text = summary.inner_text()
    assert "message types from\tros2_lyrical" in text
    assert "decoded with the ros2_lyrical typestore" in text
    assert "topic /sonar/front (sensor_msgs/msg/Range): 121 of 121 messages" in text
    # the distro chosen at upload decodes the sonar's ranges
    page.fill("#run-upload-typestore", "ros2_humble")
    page.set_input_files("#run-upload", str(zip_folder(bag, tmp_path / "humble2.zip")))
    page.wait_for_function(
        "() => document.querySelector('#run-summary').innerText.includes('ros2_humble')"
    )
    text = page.inner_text("#run-summary")
    assert "message types from\tros2_humble" in text and "/sonar/front" not in text
