"""Camera images kept in an imported run's log: listed with the pose they were taken at, served.

The import (``weed_core.runlog.foreign``) stores each picture as an MCAP attachment named
``weed.image/NNNN`` and their poses as the ``weed.images`` metadata record; the reader leaves
the attachments' data on disk, so listing costs the summary only and one image one record.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from app.errors import ApiError
from weed_core.geo import LocalFrame
from weed_core.runlog.foreign.convert import META_IMAGES
from weed_core.runlog.mcap_read import McapFile


def _index(f: McapFile) -> list[dict[str, Any]]:
    raw = f.contents.metadata.get(META_IMAGES, {}).get("json", "[]")
    try:
        items = json.loads(raw)
    except ValueError:
        return []
    return [i for i in items if isinstance(i, dict) and i.get("name") in f.contents.images]


def list_images(path: Path, origin: tuple[float, float], base_url: str) -> list[dict[str, Any]]:
    """Return the run's images: index, t_s, lat, lon, heading_deg (compass), format, url."""
    with McapFile(path) as f:
        items = _index(f)
    frame = LocalFrame(*origin)
    out = []
    for n, item in enumerate(items):
        lat, lon = frame.to_geodetic(float(item["x_m"]), float(item["y_m"]))
        heading = (90.0 - float(item["yaw_rad"]) * 57.29577951308232) % 360.0
        out.append(
            {
                "index": n,
                "t_s": round(float(item["t_s"]), 3),
                "lat": round(lat, 8),
                "lon": round(lon, 8),
                "heading_deg": round(heading, 2),
                "format": str(item.get("format", "")),
                "url": f"{base_url}/{n}",
            }
        )
    return out


def image(path: Path, n: int) -> tuple[str, bytes]:
    """Return (media type, data) of image ``n``; 404 when the run has no such image."""
    with McapFile(path) as f:
        items = _index(f)
        if not 0 <= n < len(items):
            raise ApiError(404, f"the run has no image {n} (it has {len(items)})")
        _name, media_type, data = f.attachment_at(f.contents.images[items[n]["name"]])
    return media_type, data
