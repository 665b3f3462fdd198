"""Keep the 3D replay's labels apart on screen as the opening (overview) camera shows them.

Labels are drawn at a constant screen size, so on a 2 km scene seen whole, two places 30 m
apart put their labels on the same pixels. Grouping by ground cells (model._declutter) leaves
neighbours in adjacent cells touching; this works in screen space instead: each label's box
is projected through the overview camera and, where it would touch one already placed, the
label is lifted (it floats higher above its place, like a taller pin) until it is clear, or,
when no lift within reach clears it, merged into the label it hits as "(+n more)".
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from app.replay.model import Label, count_of, strip_count

# The view the labels are laid out for: the smallest replay tab we plan for (labels keep their
# pixel size, so a larger tab only spreads the scene out further between them).
REFERENCE_VIEW_PX = (900, 640)
OVERVIEW_VFOV_DEG = 75.0  # the opening camera's vertical field of view (viser's own default)
LABEL_FONT_SCREEN_SCALE = 0.7
LABEL_EM_PX = 12.0 * LABEL_FONT_SCREEN_SCALE  # viser: a 12 CSS px em at screen scale 1
CHAR_WIDTH_EM = 0.62  # a generous average advance of the sans-serif stack viser draws with
BOX_HEIGHT_EM = 1.6  # line height plus viser's background padding
GAP_PX = 3.0  # clear space kept between two labels
MAX_LIFT_STEPS = 6  # how many box heights a label may float above its place


@dataclass(frozen=True)
class Camera:
    """A pinhole camera looking from position at look_at, z up."""

    position: tuple[float, float, float]
    look_at: tuple[float, float, float]
    vfov_rad: float
    size_px: tuple[int, int]

    def project(self, point: tuple[float, float, float]) -> tuple[float, float] | None:
        """Return the screen pixel (x right, y down) of a point, or None behind the camera."""
        pos = np.asarray(self.position, np.float64)
        fwd = np.asarray(self.look_at, np.float64) - pos
        fwd /= np.linalg.norm(fwd)
        right = np.cross(fwd, (0.0, 0.0, 1.0))
        right /= np.linalg.norm(right)
        up = np.cross(right, fwd)
        d = np.asarray(point, np.float64) - pos
        depth = float(d @ fwd)
        if depth <= 1e-6:
            return None
        width, height = self.size_px
        focal = (height / 2.0) / math.tan(self.vfov_rad / 2.0)
        return (
            width / 2.0 + focal * float(d @ right) / depth,
            height / 2.0 - focal * float(d @ up) / depth,
        )


Box = tuple[float, float, float, float]  # left, top, right, bottom in pixels


def label_box(text: str, anchor_px: tuple[float, float], em_px: float = LABEL_EM_PX) -> Box:
    """Return the screen box of a bottom-left anchored label of text at anchor_px."""
    x, y = anchor_px
    return (x, y - BOX_HEIGHT_EM * em_px, x + len(text) * CHAR_WIDTH_EM * em_px, y)


def boxes_touch(a: Box, b: Box, gap: float = 0.0) -> bool:
    """Tell whether two boxes overlap or come closer than gap pixels."""
    return a[0] < b[2] + gap and b[0] < a[2] + gap and a[1] < b[3] + gap and b[1] < a[3] + gap


def spread_labels(labels: list[Label], camera: Camera, lift_m: float) -> list[Label]:
    """Return the labels with their final positions (lift included), none touching on screen.

    Earlier labels (targets and world items come first) keep their place; a later one floats
    up in steps of its own height on screen until it is clear, else it joins the label it
    would cover as a "(+n more)" count.
    """
    placed: list[tuple[Label, Box]] = []
    for label in labels:
        x, y, z = label.position_m
        base = (x, y, z + lift_m)
        anchor = camera.project(base)
        if anchor is None:
            placed.append((label, (0.0, 0.0, 0.0, 0.0)))
            continue
        above = camera.project((x, y, z + lift_m + 1.0))
        px_per_m = max(1e-6, anchor[1] - above[1]) if above else 1e-6
        step_m = (BOX_HEIGHT_EM * LABEL_EM_PX + GAP_PX) / px_per_m
        first_hit: int | None = None
        for k in range(MAX_LIFT_STEPS + 1):
            point = (x, y, z + lift_m + k * step_m)
            at = camera.project(point)
            if at is None:
                break
            box = label_box(label.text, at)
            hits = [i for i, (_, other) in enumerate(placed) if boxes_touch(box, other, GAP_PX)]
            if not hits:
                placed.append((Label(label.text, point), box))
                break
            if first_hit is None:
                first_hit = hits[0]
        else:
            assert first_hit is not None
            _merge_into(placed, first_hit, label, camera)
    return [label for label, _ in placed]


def _merge_into(placed: list[tuple[Label, Box]], i: int, label: Label, camera: Camera) -> None:
    """Fold label into placed[i] as a count, keeping placed[i]'s place."""
    host, _ = placed[i]
    total = count_of(host) - 1 + count_of(label)
    text = f"{strip_count(host.text)} (+{total} more)"
    at = camera.project(host.position_m)
    placed[i] = (Label(text, host.position_m), label_box(text, at) if at else placed[i][1])


def overview_label_camera(
    position: tuple[float, float, float], look_at: tuple[float, float, float]
) -> Camera:
    """The camera labels are laid out for: the overview pose in the reference view."""
    return Camera(position, look_at, math.radians(OVERVIEW_VFOV_DEG), REFERENCE_VIEW_PX)
