"""Camera pictures of a run for the 3D replay: read from the log, shrunk to small textures.

Each picture becomes a textured camera frustum at the pose it was taken at. A full-size JPEG
per frustum would make the scene (sent to every tab, and inlined in a downloaded ``.html``)
as large as the log's camera stream, so every picture is decoded with Pillow, scaled down to
at most :data:`TEXTURE_WIDTH_PX` wide and re-encoded as JPEG, and at most
:data:`MAX_TEXTURED` pictures are kept, spread evenly over the run. An imported run's
textures are made once at import (:mod:`app.thumbnails`) and read from there.
"""

from __future__ import annotations

import math
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from weed_core.runlog.data import RunData
from weed_core.runlog.errors import RunLogError

# 320 px wide is enough to recognise a plant in a frustum a metre or two across on screen, and
# makes a texture of some 10-20 kB; 120 of them keep a scene (and a downloaded page) to a
# couple of megabytes, and stay well under the ~300 frustums at which viser's client was
# measured to slow down (viser PR #54).
TEXTURE_WIDTH_PX = 320
MAX_TEXTURED = 120
JPEG_QUALITY = 75  # of the textures viser sends


@dataclass(frozen=True)
class Picture:
    """One camera picture placed in the local frame: where, when, which way, and its texture."""

    t_s: float
    x_m: float
    y_m: float
    yaw_rad: float
    rgb: np.ndarray  # (H, W, 3) uint8, already scaled down (viser sends it as JPEG)

    @property
    def aspect(self) -> float:
        """Width over height of the picture."""
        h, w = self.rgb.shape[:2]
        return w / h if h else 4.0 / 3.0


def texture(data: bytes, width_px: int = TEXTURE_WIDTH_PX) -> np.ndarray | None:
    """Decode a JPEG/PNG picture and scale it to at most ``width_px`` wide; None if unreadable.

    None too for a picture whose header says it decodes to more than
    :data:`app.thumbnails.MAX_PICTURE_PIXELS` (it is never decoded).
    """
    from app.thumbnails import shrink

    return shrink(data, width_px)


def spread(count: int, cap: int) -> list[int]:
    """Return at most ``cap`` indices of ``range(count)`` spread evenly, first and last kept."""
    if count <= cap:
        return list(range(count))
    if cap <= 1:
        return [0][:cap]
    return sorted({round(k * (count - 1) / (cap - 1)) for k in range(cap)})


def load_pictures(path: Path, data: RunData, cap: int = MAX_TEXTURED) -> list[Picture]:
    """Read a run log's camera pictures with their poses; [] when it has none or cannot say.

    The poses are those the map's thumbnails use (``app.runimages``): an imported ROS log's
    stored image poses, or a Foxglove log's pictures placed at the run's pose at their time.
    An import keeps the textures it made (:mod:`app.thumbnails`); those are used when there.
    """
    from app import runimages
    from app.thumbnails import read_thumbnails

    try:
        kept = read_thumbnails(path)
    except (OSError, ValueError, KeyError, zipfile.BadZipFile):
        kept = None  # a damaged thumbnail file: the pictures are decoded from the log
    if kept is not None:
        picked = [kept[i] for i in spread(len(kept), cap)]
        return [Picture(p["t_s"], p["x_m"], p["y_m"], p["yaw_rad"], rgb=rgb) for p, rgb in picked]

    try:
        poses = runimages.local_images(path, data)
    except (OSError, ValueError, RunLogError):
        return []  # the replay still shows the run; the map's image list reports the problem
    chosen = spread(len(poses), cap)
    try:
        raw = runimages.image_data(path, chosen)
    except (OSError, ValueError, RunLogError):
        return []
    out: list[Picture] = []
    for n in chosen:
        item = poses[n]
        made = texture(raw[n][1]) if n in raw else None
        values = tuple(float(item[k]) for k in ("t_s", "x_m", "y_m", "yaw_rad"))
        if made is None or not all(math.isfinite(v) for v in values):
            continue
        t_s, x_m, y_m, yaw_rad = values
        out.append(Picture(t_s, x_m, y_m, yaw_rad, rgb=made))
    return out
