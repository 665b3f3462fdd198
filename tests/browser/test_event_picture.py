"""The event popup of an imported run shows the camera picture taken nearest the event."""

from __future__ import annotations

import io
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
from PIL import Image

from tests.rosbag_util import T0_NS, drive_messages, write_mcap_ros2

pytestmark = pytest.mark.browser


def _picture(colour: tuple[int, int, int]) -> bytes:
    buf = io.BytesIO()
    Image.new("RGB", (80, 60), colour).save(buf, format="JPEG", quality=85)
    return buf.getvalue()


PICTURES = {2.0: _picture((250, 20, 20)), 40.0: _picture((20, 20, 250))}  # t_s -> JPEG


def _messages() -> Iterator[tuple[str, str, int, dict[str, Any]]]:
    """The drive without its own pictures, plus one 2 s after the start and one at 40 s."""
    for topic, typ, t_ns, msg in drive_messages(images=False):
        yield topic, typ, t_ns, msg
        t_s = (t_ns - T0_NS) / 1e9
        if round(t_s, 1) in PICTURES and topic == "/imu/data":
            header = {"stamp": {"sec": t_ns // 10**9, "nanosec": t_ns % 10**9}, "frame_id": "cam"}
            img = {"header": header, "format": "jpeg", "data": PICTURES[round(t_s, 1)]}
            yield "/camera/image/compressed", "sensor_msgs/msg/CompressedImage", t_ns, img


def test_event_popup_shows_the_nearest_picture_and_opens_the_full_one(
    page: Any, api: httpx.Client, tmp_path: Path
) -> None:
    write_mcap_ros2(tmp_path / "drive.mcap", _messages())
    page.wait_for_selector("body.ready")
    page.keyboard.press("4")
    page.fill("#run-upload-topics", "gps=/gps/fix pose=/odom")
    page.set_input_files("#run-upload", str(tmp_path / "drive.mcap"))
    page.locator("path.run-track").wait_for()
    thumbs = page.locator(".run-thumb-icon img.run-thumb")
    thumbs.first.wait_for()
    assert thumbs.count() == 2
    # The mission start (t = 0) was 2 s before the first picture: its popup shows that one.
    page.locator(".event-icon.ev-start").first.click()
    popup = page.locator(".leaflet-popup .event-popup")
    popup.wait_for()
    link = popup.locator("a.event-picture")
    link.wait_for()
    page.wait_for_function(
        "() => document.querySelector('.event-popup a.event-picture img').naturalWidth === 80"
    )
    assert "camera, t = 2.0 s (+2.0 s)" in popup.inner_text()
    assert link.get_attribute("target") == "_blank"
    href = link.get_attribute("href")
    assert href is not None and href.endswith("/images/0")
    full = api.get(href)
    assert full.status_code == 200 and full.content == PICTURES[2.0]
    # Clicking it opens the full picture in a new tab.
    with page.context.expect_page() as tab_info:
        link.click()
    tab = tab_info.value
    tab.wait_for_load_state()
    assert tab.url.endswith("/images/0")
    tab.close()
    # The log has no other event; what another event's popup would get, by its time: the
    # nearest picture within 3 s, and none farther off (a picture of elsewhere).
    nearest = page.evaluate(
        "() => [10, 38.5, 41.9, 43.1]"
        ".map((t) => window.weedApp.run.images.nearest(t)?.index ?? null)"
    )
    assert nearest == [None, 1, 1, None]
