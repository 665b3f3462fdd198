"""Keep the 3D replay's labels apart on screen, and out from under the control panel.

Labels are drawn at a constant screen size, so on a 2 km scene seen whole, two places 30 m
apart put their labels on the same pixels. Grouping by ground cells (model._declutter) leaves
neighbours in adjacent cells touching; this works in screen space instead: each label's box
is projected through the camera (the opening one when the scene is built, then the one the
browser reports, so zooming out re-lays them) and, where it would touch one already placed or
the panel, the label is turned to grow leftwards from its place, or lifted (it floats higher
above its place, like a taller pin) until it is clear, or, when nothing within reach clears
it, merged into the label it hits as "(+n more)". A label whose place is under the panel or
off the screen is hidden until the view moves.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from app.replay.model import Label, count_of, strip_count

# The view the labels are laid out for before the browser reports its own: the smallest replay
# tab we plan for (labels keep their pixel size, so a larger tab spreads the scene further).
REFERENCE_VIEW_PX = (900, 640)
OVERVIEW_VFOV_DEG = 75.0  # the opening camera's vertical field of view (viser's own default)
# viser's control panel (control_width="large") floats over the canvas: 384 px wide, 15 px from
# the right edge (measured in Chromium, tests/replay/test_browser_finale.py).
PANEL_WIDTH_PX = 384.0
PANEL_MARGIN_PX = 15.0
# 0.9 of viser's 12 px em: 10.8 px text, readable at 2 km (0.7, 8.4 px, was hard to read).
LABEL_FONT_SCREEN_SCALE = 0.9
LABEL_EM_PX = 12.0 * LABEL_FONT_SCREEN_SCALE  # viser: a 12 CSS px em at screen scale 1
CHAR_WIDTH_EM = 0.62  # a generous average advance of the sans-serif stack viser draws with
BOX_HEIGHT_EM = 1.6  # line height plus viser's background padding
GAP_PX = 3.0  # clear space kept between two labels
MAX_LIFT_STEPS = 6  # how many box heights a label may float above its place
LEFT, RIGHT = "bottom-left", "bottom-right"  # a label grows right of its place, or left


@dataclass(frozen=True)
class PlacedLabel(Label):
    """A label where the scene draws it: its anchor, and whether it is shown at all."""

    anchor: str = LEFT
    visible: bool = True


@dataclass(frozen=True)
class Camera:
    """A pinhole camera looking from position at look_at, z up."""

    position: tuple[float, float, float]
    look_at: tuple[float, float, float]
    vfov_rad: float
    size_px: tuple[int, int]
    panel: bool = True  # viser's control panel floats over the view (not in a downloaded file)

    def __post_init__(self) -> None:
        # The basis and focal length, once: a layout projects each label a dozen times.
        pos = np.asarray(self.position, np.float64)
        fwd = np.asarray(self.look_at, np.float64) - pos
        fwd /= np.linalg.norm(fwd)
        right = np.cross(fwd, (0.0, 0.0, 1.0))
        right /= np.linalg.norm(right)
        up = np.cross(right, fwd)
        focal = (self.size_px[1] / 2.0) / math.tan(self.vfov_rad / 2.0)
        basis = tuple(tuple(float(v) for v in axis) for axis in (fwd, right, up))
        object.__setattr__(self, "_basis", basis)
        object.__setattr__(self, "_focal", focal)

    def project(self, point: tuple[float, float, float]) -> tuple[float, float] | None:
        """Return the screen pixel (x right, y down) of a point, or None behind the camera."""
        fwd, right, up = self._basis  # type: ignore[attr-defined]
        d = [p - q for p, q in zip(point, self.position, strict=True)]
        depth = d[0] * fwd[0] + d[1] * fwd[1] + d[2] * fwd[2]
        if depth <= 1e-6:
            return None
        f = self._focal / depth  # type: ignore[attr-defined]
        width, height = self.size_px
        return (
            width / 2.0 + f * (d[0] * right[0] + d[1] * right[1] + d[2] * right[2]),
            height / 2.0 - f * (d[0] * up[0] + d[1] * up[1] + d[2] * up[2]),
        )

    @property
    def distance_m(self) -> float:
        """The distance from the camera to its look-at point, m."""
        return float(np.linalg.norm(np.subtract(self.position, self.look_at)))


Box = tuple[float, float, float, float]  # left, top, right, bottom in pixels


def label_box(
    text: str, anchor_px: tuple[float, float], em_px: float = LABEL_EM_PX, anchor: str = LEFT
) -> Box:
    """Return the screen box of a bottom-left (or bottom-right) anchored label at anchor_px."""
    x, y = anchor_px
    width = len(text) * CHAR_WIDTH_EM * em_px
    left = x if anchor == LEFT else x - width
    return (left, y - BOX_HEIGHT_EM * em_px, left + width, y)


def boxes_touch(a: Box, b: Box, gap: float = 0.0) -> bool:
    """Tell whether two boxes overlap or come closer than gap pixels."""
    return a[0] < b[2] + gap and b[0] < a[2] + gap and a[1] < b[3] + gap and b[1] < a[3] + gap


def panel_box(size_px: tuple[int, int], panel: bool = True) -> Box:
    """Return the part of a view of this size that viser's control panel may cover."""
    width, height = size_px
    left = width - PANEL_MARGIN_PX - PANEL_WIDTH_PX if panel else float(width)
    return (left, 0.0, float(width), float(height))


def covered_boxes(size_px: tuple[int, int], panel: bool = True) -> list[Box]:
    """Return where no label may go: under the panel and beyond the view's four edges."""
    w, h = float(size_px[0]), float(size_px[1])
    far = 1e7
    return [
        panel_box(size_px, panel),
        (-far, -far, 0.0, far),
        (w, -far, far, far),
        (-far, -far, far, 0.0),
        (-far, h, far, far),
    ]


def _inside(point: tuple[float, float], box: Box) -> bool:
    return box[0] <= point[0] <= box[2] and box[1] <= point[1] <= box[3]


def spread_labels(labels: list[Label], camera: Camera, lift_m: float) -> list[PlacedLabel]:
    """Return the labels with their final positions (lift included), none touching on screen.

    Earlier labels (targets and world items come first) keep their place; a later one grows
    leftwards or floats up in steps of its own height on screen until it is clear of the
    others and of the panel, else it joins the label it would cover as a "(+n more)" count,
    and the layout starts again (the longer text may now reach a neighbour). A label whose
    place is under the panel or off the screen is kept, hidden, so the counts of all returned
    labels still add up to every label given.
    """
    group = list(labels)
    while True:
        placed, hidden, merge = _layout_once(group, camera, lift_m)
        if merge is None:
            return placed + hidden
        loser, host = merge
        total = count_of(group[host]) - 1 + count_of(group[loser])
        first = group[host]
        group[host] = Label(f"{strip_count(first.text)} (+{total} more)", first.position_m)
        del group[loser]


def _layout_once(
    labels: list[Label], camera: Camera, lift_m: float
) -> tuple[list[PlacedLabel], list[PlacedLabel], tuple[int, int] | None]:
    """Place labels in order; stop at the first that fits nowhere: (its index, its host's)."""
    width, height = camera.size_px
    covered = covered_boxes(camera.size_px, camera.panel)
    screen = (0.0, 0.0, float(width), float(height))
    placed: list[tuple[PlacedLabel, Box, int]] = []
    hidden: list[PlacedLabel] = []
    for index, label in enumerate(labels):
        x, y, z = label.position_m
        base = (x, y, z + lift_m)
        anchor = camera.project(base)
        if anchor is None or not _inside(anchor, screen) or _inside(anchor, covered[0]):
            hidden.append(PlacedLabel(label.text, base, visible=False))
            continue
        above = camera.project((x, y, z + lift_m + 1.0))
        px_per_m = max(1e-6, anchor[1] - above[1]) if above else 1e-6
        step_m = (BOX_HEIGHT_EM * LABEL_EM_PX + GAP_PX) / px_per_m
        first_hit: int | None = None
        spot: tuple[PlacedLabel, Box, int] | None = None
        for k in range(MAX_LIFT_STEPS + 1):
            point = (x, y, z + lift_m + k * step_m)
            at = camera.project(point)
            if at is None:
                break
            for side in (LEFT, RIGHT):
                box = label_box(label.text, at, anchor=side)
                hits = [j for _, other, j in placed if boxes_touch(box, other, GAP_PX)]
                if not hits and not any(boxes_touch(box, c) for c in covered):
                    spot = (PlacedLabel(label.text, point, side), box, index)
                    break
                if first_hit is None and hits:
                    first_hit = hits[0]
            if spot is not None:
                break
        if spot is not None:
            placed.append(spot)
        elif first_hit is None:  # only the panel or the screen's edge is in the way
            hidden.append(PlacedLabel(label.text, base, visible=False))
        else:
            return [], [], (index, first_hit)
    return [p for p, _, _ in placed], hidden, None


def overview_label_camera(
    position: tuple[float, float, float], look_at: tuple[float, float, float], panel: bool = True
) -> Camera:
    """The camera labels are laid out for: the overview pose in the reference view."""
    return Camera(position, look_at, math.radians(OVERVIEW_VFOV_DEG), REFERENCE_VIEW_PX, panel)
