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

from app.replay.labels import LABEL_FONT_SCREEN_SCALE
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
# viser's font stack, a fifth of a line of padding), at the label positions and anchors the
# scene holds, projected through the camera the browser reports. The control panel is HTML:
# its box is read from the page.
VISER_LABEL_FONT = (
    '-apple-system, BlinkMacSystemFont, "Segoe UI", "Roboto", "Helvetica Neue", Arial, sans-serif'
)
MEASURE = """([texts, font]) => { const ctx = document.createElement('canvas').getContext('2d');
    ctx.font = font; const m = ctx.measureText('Hg');
    return { line: m.fontBoundingBoxAscent + m.fontBoundingBoxDescent,
             widths: texts.map(t => ctx.measureText(t).width) }; }"""
# viser's control panel: the tallest Mantine paper on the right half of the page.
PANEL = """() => { let best = null;
    for (const e of document.querySelectorAll('.mantine-Paper-root')) {
        const r = e.getBoundingClientRect();
        if (r.left > window.innerWidth / 2 && (!best || r.height > best[3] - best[1]))
            best = [r.left, r.top, r.right, r.bottom]; }
    return best; }"""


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


Box = tuple[float, float, float, float]


def _label_boxes(page: Any, view: Any) -> list[tuple[str, Box]]:
    """The screen boxes of the labels the scene shows, through the camera the browser reports."""
    camera = view.client.camera
    labels = [
        (k, v) for k, v in view.static.handles.items() if k.startswith("label/") and v.visible
    ]
    em = 12 * LABEL_FONT_SCREEN_SCALE
    texts = [handle.text for _, handle in labels]
    measured = page.evaluate(MEASURE, [texts, f"{em}px {VISER_LABEL_FONT}"])
    pad = measured["line"] * 0.2
    boxes = []
    for (name, handle), width in zip(labels, measured["widths"], strict=True):
        at = _project(camera, handle.position)
        assert at is not None, f"{name} is behind the camera"
        x, y = at
        left = x if handle.anchor == "bottom-left" else x - width - pad
        boxes.append((handle.text, (left, y - measured["line"] - pad, left + width + pad, y)))
    return boxes


def _overlaps(a: Box, b: Box) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def _assert_apart_and_beside_the_panel(page: Any, view: Any, at_least: int) -> None:
    boxes = _label_boxes(page, view)
    assert len(boxes) >= at_least, f"only {len(boxes)} labels shown"
    touching = [
        (a, b) for i, (a, ba) in enumerate(boxes) for b, bb in boxes[i + 1 :] if _overlaps(ba, bb)
    ]
    assert not touching, f"labels overlapping on screen: {touching}"
    panel = page.evaluate(PANEL)
    assert panel is not None and panel[2] - panel[0] > 300, f"no control panel found: {panel}"
    under = [text for text, box in boxes if _overlaps(box, tuple(panel))]
    assert not under, f"labels under the control panel {panel}: {under}"


def _reported(view: Any, check: Any, what: str) -> None:
    """Wait until the camera the browser reports passes check and the labels follow it."""
    poll(
        lambda: view.client.camera,
        lambda cam: cam.image_height >= 100 and check(cam),
        what,
        timeout_s=60,
    )
    cam = view.client.camera
    poll(
        lambda: view.label_camera,
        lambda laid: (
            laid is not None
            and laid.size_px == (cam.image_width, cam.image_height)
            and np.allclose(laid.position, cam.position, rtol=0.02, atol=5.0)
        ),
        "the labels were not laid out for the browser's camera",
        timeout_s=30,
    )
    time.sleep(1.0)  # the label updates reach the page


def test_finale_event_labels_never_overlap_nor_go_under_the_panel(
    browser: Any,  # noqa: F811 - the fixture imported above
    finale_run: RunData,
) -> None:
    """At the opening overview and zoomed out twice as far: no two labels overlap on screen
    and none is under the control panel, whose box the page reports."""
    with _finale_tab(browser, finale_run) as (page, view):
        _first_scene(page)
        page.evaluate('() => document.getElementById("only-canvas").remove()')
        _reported(view, lambda cam: True, "the browser did not report its camera")
        count = sum(1 for k in view.static.handles if k.startswith("label/"))
        assert count >= 8, "the finale should carry its event and target labels"
        _assert_apart_and_beside_the_panel(page, view, at_least=8)
        # Zoomed out (the server moves this tab's camera, the browser reports it back).
        cam = view.client.camera
        pos, look = np.asarray(cam.position, float), np.asarray(cam.look_at, float)
        far = look + (pos - look) * 2.0
        cam.position = tuple(far)  # viser moves look_at with the position: set it back after
        cam.look_at = tuple(look)
        _reported(
            view,
            lambda c: (
                np.allclose(c.position, far, rtol=0.01, atol=5.0)
                and np.allclose(c.look_at, look, rtol=0.01, atol=5.0)
            ),
            "the browser did not move to the zoomed-out camera",
        )
        _assert_apart_and_beside_the_panel(page, view, at_least=4)
