"""The finale (a 2 x 2 km mission) in the live 3D replay: what the first screenshot shows."""

from __future__ import annotations

import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from app.replay.model import ROUTE_COLOURS
from app.replay.scene import ROBOT_MARKER_COLOUR, TRACK_COLOUR
from app.replay.server import ReplayServer
from app.replay.service import load_run_file
from tests.api.api_wait import poll
from weed_core.runlog.data import RunData

from .test_browser import _canvas_pixels, browser  # noqa: F401 - the module's Chromium fixture

pytestmark = [pytest.mark.browser, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]
FINALE = REPO / "missions" / "mod-finale.mission.json"


@pytest.fixture(scope="module")
def finale_run(tmp_path_factory: pytest.TempPathFactory) -> RunData:
    """The finale simulated once through the CLI (about 10 s) and read back from its MCAP log."""
    out = tmp_path_factory.mktemp("finale") / "finale.mcap"
    cmd = [sys.executable, "-m", "app.cli", "simulate", str(FINALE), "--out", str(out)]
    subprocess.run([*cmd, "--seed", "1", "--quiet"], check=True, cwd=REPO, timeout=300)
    return load_run_file(out)


def _near(pixels: np.ndarray, colour: tuple[int, int, int], tol: int) -> int:
    """Count pixels within tol (per channel) of a colour."""
    return int((np.abs(pixels - np.array(colour)).max(axis=2) <= tol).sum())


def _first_scene(page: Any, seconds: float = 90.0) -> np.ndarray:
    """The view the user gets without touching anything: once the canvas is not one flat colour,
    screenshots until two in a row (a second apart) agree, since the scene streams in piece by
    piece (on a busy machine the ground can be drawn a few seconds before the track). No wheel,
    drag or click happens here."""
    deadline = time.monotonic() + seconds
    pixels = _canvas_pixels(page)
    while float(pixels.std()) < 3.0 and time.monotonic() < deadline:
        time.sleep(1.0)
        pixels = _canvas_pixels(page)
    while time.monotonic() < deadline:
        time.sleep(1.0)
        again = _canvas_pixels(page)
        settled = float(np.abs(again - pixels).mean()) < 0.5
        pixels = again
        if settled:
            break
    return pixels


@contextmanager
def _finale_tab(chromium: Any, finale_run: RunData) -> Iterator[tuple[Any, Any]]:
    """Open the finale's replay at t = 600 s in a new tab: the page and its viser client."""
    server = ReplayServer(host="127.0.0.1", port=0)
    try:
        server.open("finale", finale_run)
        page = chromium.new_page(viewport={"width": 900, "height": 640})
        page.goto(server.url_for("finale", t_s=600.0))
        (view,) = server.wait_for_clients(1, timeout_s=30.0)
        yield page, view
        page.close()
    finally:
        server.stop()


def test_finale_replay_opens_on_robot_track_and_routes_at_the_chosen_time(
    browser: Any,  # noqa: F811 - the fixture imported above
    finale_run: RunData,
    tmp_path: Path,
) -> None:
    with _finale_tab(browser, finale_run) as (page, view):
        # The tab opens at the time chosen in the app, not at t = 0.
        assert view.t_s == pytest.approx(600.0, abs=0.2)
        pixels = _first_scene(page)
        from PIL import Image

        Image.fromarray(pixels.astype(np.uint8)).save(tmp_path / "finale-first.png")
        white = (pixels.min(axis=2) >= 245).mean()
        assert white < 0.97, f"{white:.1%} of the first screenshot is white: the scene is clipped"
        assert _near(pixels, TRACK_COLOUR, 40) > 50, "the track is not in the first screenshot"
        # The robot drove most of the primary, so the track covers it: its undriven parts show.
        assert _near(pixels, ROUTE_COLOURS[0], 40) > 15, "the primary route is not visible"
        # The robot's marker is scaled to the scene, so it shows at overview distance. It is
        # lit, so its shade varies: count magenta pixels (red and blue high, green low).
        r, g, b = pixels[:, :, 0], pixels[:, :, 1], pixels[:, :, 2]
        magenta = int(((r > 200) & (b > 170) & (g < 150)).sum())
        assert ROBOT_MARKER_COLOUR == (230, 0, 200)
        assert magenta > 20, "the robot is not visible"
        # The legend names what each colour is.
        page.evaluate('() => document.getElementById("only-canvas").remove()')
        legend = page.get_by_text("Legend", exact=False).first
        legend.wait_for(timeout=60_000)
        text = page.inner_text("body")
        for what in ("track", "primary", "robot"):
            assert what in text.lower()
        # The time box applies what is typed (viser commits it as it is typed; Enter too).
        box = page.locator("input[inputmode=decimal]").first
        box.click()
        box.press("Control+a")
        box.type("900")
        box.press("Enter")
        poll(
            lambda: view.t_s,
            lambda t_s: t_s == pytest.approx(900.0, abs=0.2),
            "the replay did not move to the typed 900 s",
            timeout_s=10,
        )


# viser draws labels in WebGL, so their boxes are not in the DOM: they are rebuilt here the way
# viser lays them out (a 12 px em times the screen scale, text width as Chromium measures it in
# viser's font stack, a fifth of a line of padding), at the label positions the scene holds,
# projected through the camera the browser reports.
VISER_LABEL_FONT = (
    '-apple-system, BlinkMacSystemFont, "Segoe UI", "Roboto", "Helvetica Neue", Arial, sans-serif'
)
MEASURE = """([texts, font]) => { const ctx = document.createElement('canvas').getContext('2d');
    ctx.font = font; const m = ctx.measureText('Hg');
    return { line: m.fontBoundingBoxAscent + m.fontBoundingBoxDescent,
             widths: texts.map(t => ctx.measureText(t).width) }; }"""


def _project(camera: Any, point: Any) -> tuple[float, float] | None:
    """The screen pixel of a world point through the browser's camera (None behind it)."""
    pos = np.asarray(camera.position, float)
    fwd = np.asarray(camera.look_at, float) - pos
    fwd /= np.linalg.norm(fwd)
    right = np.cross(fwd, np.asarray(camera.up_direction, float))
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    d = np.asarray(point, float) - pos
    depth = float(d @ fwd)
    if depth <= 0:
        return None
    w, h = camera.image_width, camera.image_height
    focal = (h / 2) / np.tan(camera.fov / 2)
    return w / 2 + focal * float(d @ right) / depth, h / 2 - focal * float(d @ up) / depth


def test_finale_event_labels_do_not_touch_on_the_opening_view(
    browser: Any,  # noqa: F811 - the fixture imported above
    finale_run: RunData,
) -> None:
    """Item 1: at the opening overview no two labels' boxes touch on screen."""
    with _finale_tab(browser, finale_run) as (page, view):
        _first_scene(page)
        camera = view.client.camera
        poll(
            lambda: camera.image_height,
            lambda height: height >= 100,
            "the browser did not report its camera",  # it does once it has drawn
            timeout_s=10,
        )
        labels = [(k, v) for k, v in view.static.handles.items() if k.startswith("label/")]
        assert len(labels) >= 8, "the finale should carry its event and target labels"
        em = 12 * 0.7
        texts = [handle.text for _, handle in labels]
        measured = page.evaluate(MEASURE, [texts, f"{em}px {VISER_LABEL_FONT}"])
        pad = measured["line"] * 0.2
        boxes = []
        for (name, handle), width in zip(labels, measured["widths"], strict=True):
            at = _project(camera, handle.position)
            assert at is not None, f"{name} is behind the opening camera"
            x, y = at
            boxes.append((name, (x, y - measured["line"] - pad, x + width + pad, y)))
        on_screen = [
            (n, b) for n, b in boxes if b[2] > 0 and b[0] < camera.image_width and b[3] > 0
        ]
        assert len(on_screen) >= 8
        touching = [
            (a, b)
            for i, (a, ba) in enumerate(on_screen)
            for b, bb in on_screen[i + 1 :]
            if ba[0] < bb[2] and bb[0] < ba[2] and ba[1] < bb[3] and bb[1] < ba[3]
        ]
        assert not touching, f"labels touching on screen: {touching}"
