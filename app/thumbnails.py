"""A run's camera pictures, shrunk once at import and kept beside its log for the 3D replay.

The replay textures each frustum with a picture scaled to 320 px (:mod:`app.replay.pictures`).
Decoding the originals on every replay made a 108 KB log of 13,000 x 13,000 PNGs (just under
Pillow's bomb threshold) cost 13-18 s and +940 MB per ``replay.html``, and four concurrent
``replay.viser`` downloads 3.4 GB, which any viewer could ask for. Now:

- a picture's size is read from its header before it is decoded, and one that would decode to
  more than :data:`MAX_PICTURE_PIXELS` (after JPEG's reduced-scale decoding) is left out;
- the import (in its worker process, :mod:`app.importtasks`) decodes the pictures the replay
  shows once, and keeps them as ``<run>.mcap.thumbs.zip`` (JPEGs and their poses);
- the replay reads those thumbnails (a few KB each) for everyone, planners and viewers alike.
"""

from __future__ import annotations

import io
import json
import warnings
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

# Decoded pixels per picture: 16 MP is 48 MB of RGB, once, in an import worker. A 24 MP
# camera JPEG passes (it is decoded at 1/8 scale); a 13,000 x 13,000 PNG (169 MP) does not.
MAX_PICTURE_PIXELS = 16_000_000
THUMB_QUALITY = 90  # the replay re-encodes at 75 for viser; keep the stored copy finer
SUFFIX = ".thumbs.zip"


def thumbs_path(log: Path) -> Path:
    """Where the thumbnails of the run log ``log`` are kept."""
    return log.with_name(log.name + SUFFIX)


def shrink(data: bytes, width_px: int) -> np.ndarray | None:
    """Decode a picture to at most ``width_px`` wide; None if unreadable or too many pixels.

    The pixel count comes from the header (``Image.open`` reads no pixels); JPEGs are decoded
    at a reduced scale (``draft``) first, so only what that leaves is counted.
    """
    from PIL import Image, UnidentifiedImageError

    try:
        with warnings.catch_warnings():
            # Pillow warns of sizes past its own threshold; the cap below decides here.
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            with Image.open(io.BytesIO(data)) as im:
                im.draft("RGB", (width_px, width_px))
                w, h = im.size
                if w * h > MAX_PICTURE_PIXELS:
                    return None
                rgb = im.convert("RGB")
    except (UnidentifiedImageError, OSError, ValueError, Image.DecompressionBombError):
        return None
    if rgb.width > width_px:
        height = max(1, round(rgb.height * width_px / rgb.width))
        rgb = rgb.resize((width_px, height), Image.Resampling.BILINEAR)
    return np.asarray(rgb, dtype=np.uint8)


def _jpeg(rgb: np.ndarray) -> bytes:
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(rgb).save(buf, format="JPEG", quality=THUMB_QUALITY)
    return buf.getvalue()


def write_thumbnails(log: Path, data: Any) -> int:
    """Shrink the pictures the replay shows of run ``log`` (RunData ``data``); return how many.

    Nothing is written when the run has no pictures. Pictures too large or unreadable are
    left out (their frustum keeps its pose in the run, untextured).
    """
    from app import runimages
    from app.replay.pictures import MAX_TEXTURED, TEXTURE_WIDTH_PX, spread

    poses = runimages.local_images(log, data)
    if not poses:
        return 0
    chosen = spread(len(poses), MAX_TEXTURED)
    raw = runimages.image_data(log, chosen)
    index = []
    tmp = thumbs_path(log).with_suffix(".tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_STORED) as z:
        for n in chosen:
            rgb = shrink(raw[n][1], TEXTURE_WIDTH_PX) if n in raw else None
            if rgb is None:
                continue
            name = f"{n:04d}.jpg"
            z.writestr(name, _jpeg(rgb))
            pose = {k: float(poses[n][k]) for k in ("t_s", "x_m", "y_m", "yaw_rad")}
            index.append({"file": name, **pose})
        z.writestr("index.json", json.dumps(index))
    tmp.replace(thumbs_path(log))
    return len(index)


def read_thumbnails(log: Path) -> list[tuple[dict[str, float], np.ndarray]] | None:
    """Return (pose, RGB) of the kept thumbnails of ``log``; None when none were kept."""
    from PIL import Image

    path = thumbs_path(log)
    if not path.is_file():
        return None
    out = []
    with zipfile.ZipFile(path) as z:
        for item in json.loads(z.read("index.json")):
            with Image.open(io.BytesIO(z.read(item["file"]))) as im:
                rgb = np.asarray(im.convert("RGB"), dtype=np.uint8)
            out.append(({k: float(item[k]) for k in ("t_s", "x_m", "y_m", "yaw_rad")}, rgb))
    return out
