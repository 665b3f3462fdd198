"""Frame the replay's opening view in the part of the tab the control panel leaves free.

viser's control panel floats over the right of the canvas (384 px of a 900 px tab), so a view
centred on the canvas put the east of a 2 km scene, and its labels, under the panel. The
opening camera keeps its direction (from the south, 50 degrees up) and is moved sideways and
back until the scene's ground box fills the uncovered part of the reference tab. A downloaded
``.viser`` / ``.html`` file has no panel (its player shows the scene only): it uses the whole tab.
"""

from __future__ import annotations

import math

from app.replay.labels import (
    OVERVIEW_VFOV_DEG,
    REFERENCE_VIEW_PX,
    Camera,
    panel_box,
)

ELEVATION_DEG = 50.0
MARGIN_PX = 12.0  # free space kept around the scene on screen
TOP_MARGIN_PX = 40.0  # ... and more above it, for the labels of the far edge
FIT_ROUNDS = 40

Vec3 = tuple[float, float, float]


def free_box(
    size_px: tuple[int, int] = REFERENCE_VIEW_PX, panel: bool = True
) -> tuple[float, float, float, float]:
    """Return the screen box (left, top, right, bottom) the scene is framed into."""
    right = panel_box(size_px, panel)[0] - MARGIN_PX
    return (MARGIN_PX, TOP_MARGIN_PX, right, size_px[1] - MARGIN_PX)


def _camera(look: Vec3, dist: float, size_px: tuple[int, int]) -> Camera:
    el = math.radians(ELEVATION_DEG)
    pos = (look[0], look[1] - dist * math.cos(el), look[2] + dist * math.sin(el))
    return Camera(pos, look, math.radians(OVERVIEW_VFOV_DEG), size_px)


def fit_overview(
    extent_m: tuple[float, float, float, float],
    span_m: float,
    size_px: tuple[int, int] = REFERENCE_VIEW_PX,
    panel: bool = True,
) -> tuple[Vec3, Vec3]:
    """Return the camera (position, look-at) whose view puts the extent inside the free box.

    A fixed-point search: each round shifts the look-at point by the pixels the ground box is
    off the free box's centre (converted at the look-at's depth) and scales the distance by
    how much too large or small the box is; 40 rounds settle to under a pixel.
    """
    x0, y0, x1, y1 = extent_m
    corners = [(x0, y0, 0.0), (x1, y0, 0.0), (x0, y1, 0.0), (x1, y1, 0.0)]
    left, top, right, bottom = free_box(size_px, panel)
    look = ((x0 + x1) / 2.0, (y0 + y1) / 2.0, 0.0)
    dist = span_m * 0.9
    focal = (size_px[1] / 2.0) / math.tan(math.radians(OVERVIEW_VFOV_DEG) / 2.0)
    sin_el = math.sin(math.radians(ELEVATION_DEG))
    for _ in range(FIT_ROUNDS):
        cam = _camera(look, dist, size_px)
        pts = [p for p in (cam.project(c) for c in corners) if p is not None]
        if len(pts) < len(corners):  # a corner behind the camera: step back and retry
            dist *= 1.5
            continue
        xs, ys = [p[0] for p in pts], [p[1] for p in pts]
        dx = (left + right) / 2.0 - (min(xs) + max(xs)) / 2.0
        dy = (top + bottom) / 2.0 - (min(ys) + max(ys)) / 2.0
        ratio = max((max(xs) - min(xs)) / (right - left), (max(ys) - min(ys)) / (bottom - top))
        # Moving the look-at east moves the scene left on screen; north moves it down.
        look = (look[0] - dx * dist / focal, look[1] + dy * dist / focal / sin_el, 0.0)
        dist *= ratio**0.7
    cam = _camera(look, dist * 1.01, size_px)
    return cam.position, cam.look_at
