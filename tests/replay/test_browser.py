"""A real headless Chromium renders the replay: live from the server, and the offline file."""

from __future__ import annotations

import io
import time
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from PIL import Image

from app.replay.export import record_replay, replay_html
from app.replay.server import ReplayServer
from tests.browser_flags import CHROMIUM, WEBGL_ARGS
from weed_core.runlog.data import RunData

pytestmark = pytest.mark.browser


@pytest.fixture(scope="module")
def browser(playwright_driver: Any) -> Iterator[Any]:
    b = playwright_driver.chromium.launch(executable_path=CHROMIUM, args=WEBGL_ARGS)
    try:
        yield b
    finally:
        b.close()


# Hide every HTML overlay (control panel, notifications, playback bar) so that what is
# measured is only what WebGL drew into the canvas.
ONLY_CANVAS = "body * { visibility: hidden !important; } canvas { visibility: visible !important; }"


def _canvas_pixels(page: Any) -> np.ndarray:
    canvas = page.locator("canvas").first
    canvas.wait_for(state="visible", timeout=90_000)  # SwiftShader on a busy machine
    page.evaluate(
        """css => {
            if (document.getElementById("only-canvas")) return;
            const style = document.createElement("style");
            style.id = "only-canvas";
            style.textContent = css;
            document.head.appendChild(style);
        }""",
        ONLY_CANVAS,
    )
    # A page screenshot clipped to the canvas: element screenshots wait for the canvas to be
    # "stable", which a continuously rendering WebGL view under SwiftShader may never be.
    png = page.screenshot(clip=canvas.bounding_box(timeout=60_000), timeout=60_000)
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.int32)


def _colours(pixels: np.ndarray) -> int:
    return len({tuple(c) for c in pixels[::4, ::4].reshape(-1, 3)})


def _assert_rendered(pixels: np.ndarray) -> None:
    # A blank (or cleared-only) canvas has one colour; a rendered scene has grid lines, a
    # track, meshes and shading, so many distinct colours and real variance.
    h, w, _ = pixels.shape
    assert h > 100 and w > 100
    assert _colours(pixels) >= 20, f"only {_colours(pixels)} distinct colours in the canvas"
    assert float(pixels.std()) > 3.0


def _settle(page: Any, seconds: float = 60.0) -> np.ndarray:
    # The scene streams in after the page loads: poll until the canvas shows it.
    deadline = time.monotonic() + seconds
    pixels = _canvas_pixels(page)
    while _colours(pixels) < 20 and time.monotonic() < deadline:
        time.sleep(1.0)
        pixels = _canvas_pixels(page)
    return pixels


def _wait_for(check: Any, timeout_s: float = 30.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not check():
        assert time.monotonic() < deadline, "the browser's click did not reach the replay"
        time.sleep(0.1)


def test_live_replay_page_plays_and_renders_the_scene(browser: Any, square_run: RunData) -> None:
    server = ReplayServer(host="127.0.0.1", port=0)
    # a log that ends blocked: its outcome heads the panel (the title has it, cut in the dropdown)
    summary = {"status": "failed", "reason": "blocked"}
    blocked = replace(square_run, info=replace(square_run.info, summary=summary))
    try:
        server.open("square", blocked)
        page = browser.new_page(viewport={"width": 640, "height": 420})
        page.goto(server.url_for("square"))
        (view,) = server.wait_for_clients(1, timeout_s=30.0)
        assert view.run is not None and view.run.run_id == "square"
        view.seek(55.0)
        assert view.gui_status.content.startswith("**failed: blocked**  \n**t = 55.0 s**")
        _assert_rendered(_settle(page))
        # The timeline works from the browser: Play in the tab's panel starts its clock.
        page.evaluate('() => document.getElementById("only-canvas").remove()')
        page.get_by_role("button", name="Play").dispatch_event("click", timeout=60_000)
        _wait_for(lambda: view.playing and view.t_s >= 55.5)
        page.get_by_role("button", name="Pause").dispatch_event("click", timeout=60_000)
        _wait_for(lambda: not view.playing)
        page.close()
    finally:
        server.stop()


def test_offline_html_replay_renders_without_a_server(
    browser: Any, small_run: RunData, tmp_path: Path
) -> None:
    out = tmp_path / "replay.html"
    out.write_text(replay_html(record_replay(small_run, max_length_s=10.0)), encoding="utf-8")
    page = browser.new_page(viewport={"width": 640, "height": 420})
    page.goto(out.as_uri())
    _assert_rendered(_settle(page))
    page.close()


def _cyan(pixels: np.ndarray) -> int:
    r, g, b = pixels[..., 0], pixels[..., 1], pixels[..., 2]
    return int(((r < 90) & (g > 170) & (b > 170)).sum())


def test_offline_html_replay_draws_the_pictures_in_their_frustums(
    browser: Any, small_run: RunData, tmp_path: Path
) -> None:
    from app.replay.pictures import Picture

    # Five cyan pictures (a colour nothing else in the scene has) in a row across the middle
    # of the square, taken looking north: the overview camera, south of the scene, sees them
    # as the robot's camera did.
    cyan = np.zeros((240, 320, 3), np.uint8)
    cyan[...] = (0, 255, 255)
    pics = [Picture(1.0 + k, 6.0 + 2.0 * k, 10.0, np.pi / 2, rgb=cyan) for k in range(5)]
    counts = []
    for name, pictures in (("plain", None), ("pictures", pics)):
        out = tmp_path / f"{name}.html"
        recording = record_replay(small_run, max_length_s=5.0, pictures=pictures)
        out.write_text(replay_html(recording), encoding="utf-8")
        page = browser.new_page(viewport={"width": 640, "height": 420})
        page.goto(out.as_uri())
        pixels = _settle(page)
        _assert_rendered(pixels)
        # Textures are decoded after the scene's geometry is drawn: give them a moment.
        deadline = time.monotonic() + (30.0 if pictures else 3.0)
        while _cyan(pixels) < 200 and time.monotonic() < deadline:
            time.sleep(1.0)
            pixels = _canvas_pixels(page)
        counts.append(_cyan(pixels))
        page.close()
    plain, textured = counts
    assert plain < 20 and textured > plain + 200, counts
