"""Camera images of a run's log: listed with the pose they were taken at, and served.

A Foxglove log's ``foxglove.CompressedImage`` messages are read where they are, placed at the
run's pose at their time. The import of a ROS log (``weed_core.runlog.foreign``) stores each
picture as an MCAP attachment named ``weed.image/NNNN`` and their poses as the ``weed.images``
metadata record; the reader leaves those attachments' data on disk, so listing costs the
summary only and one image one record.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from app.errors import ApiError
from weed_core.geo import LocalFrame
from weed_core.runlog import RunData
from weed_core.runlog.foreign.convert import META_IMAGES
from weed_core.runlog.foreign.convert import media_type as media_type_of
from weed_core.runlog.mcap_read import McapFile

MAX_LOG_IMAGES = 500  # foxglove.CompressedImage messages listed from a Foxglove log
_IMAGE_SCHEMAS = ("foxglove.CompressedImage", "sensor_msgs/msg/CompressedImage")


def _logged_images(f: McapFile) -> list[tuple[int, str, bytes]]:
    """Return (log time ns, format, data) of a Foxglove log's image messages (JSON, protobuf).

    A Foxglove log is stored as it was uploaded, so its pictures are read from its messages;
    JSON ``data`` is base64, as Foxglove writes bytes in JSON.
    """
    import base64
    import binascii

    from weed_core.runlog.decode import decoder_for

    c = f.contents
    topics = {
        ch.topic
        for ch in c.channels.values()
        if (sc := c.schemas.get(ch.schema_id)) is not None and sc.name in _IMAGE_SCHEMAS
    }
    out: list[tuple[int, str, bytes]] = []
    decoders: dict[int, Any] = {}
    for ch, t_ns, raw in f.iter_messages(topics):
        if ch.topic not in topics:
            continue
        if ch.id not in decoders:
            decoders[ch.id] = decoder_for(f.path, ch, c.schemas.get(ch.schema_id))
        dec = decoders[ch.id]
        if dec is None:
            continue
        m = dec(raw)
        data = m.get("data", b"")
        if isinstance(data, str):
            try:
                data = base64.b64decode(data, validate=True)
            except (binascii.Error, ValueError):
                continue
        if isinstance(data, bytes | bytearray) and data:
            out.append((t_ns, str(m.get("format", "")), bytes(data)))
        if len(out) >= MAX_LOG_IMAGES:
            break
    return out


def _index(f: McapFile) -> list[dict[str, Any]]:
    raw = f.contents.metadata.get(META_IMAGES, {}).get("json", "[]")
    try:
        items = json.loads(raw)
    except ValueError:
        return []
    return [i for i in items if isinstance(i, dict) and i.get("name") in f.contents.images]


def _from_messages(path: Path, run: RunData) -> list[dict[str, Any]]:
    """Index a Foxglove log's image messages at the run's pose at their times."""
    from weed_core.runlog.reader import run_info

    with McapFile(path) as f:
        _, t0 = run_info(f)
        logged = _logged_images(f)
    ok = np.isfinite(run.x_m) & np.isfinite(run.y_m)
    if not ok.any():
        return []
    t, x, y = run.t_s[ok], run.x_m[ok], run.y_m[ok]
    yaw = np.unwrap(np.where(np.isfinite(run.yaw_rad[ok]), run.yaw_rad[ok], 0.0))
    items = []
    for t_ns, fmt, _data in logged:
        ts = (t_ns - t0) / 1e9
        items.append(
            {
                "t_s": ts,
                "x_m": float(np.interp(ts, t, x)),
                "y_m": float(np.interp(ts, t, y)),
                "yaw_rad": float(np.interp(ts, t, yaw)),
                "format": fmt,
            }
        )
    return items


def local_images(path: Path, run: RunData) -> list[dict[str, Any]]:
    """Return the run's images in the local frame: t_s, x_m, y_m, yaw_rad, format (by index)."""
    with McapFile(path) as f:
        items = _index(f)
    return items or _from_messages(path, run)


def image_data(path: Path, indices: list[int]) -> dict[int, tuple[str, bytes]]:
    """Return (media type, data) of several images by index, reading the log once."""
    out: dict[int, tuple[str, bytes]] = {}
    with McapFile(path) as f:
        items = _index(f)
        if items:
            for n in indices:
                if 0 <= n < len(items):
                    _name, media_type, data = f.attachment_at(f.contents.images[items[n]["name"]])
                    out[n] = (media_type, data)
            return out
        logged = _logged_images(f)
    for n in indices:
        if 0 <= n < len(logged):
            out[n] = (media_type_of(logged[n][1]), logged[n][2])
    return out


def list_images(path: Path, run: RunData, base_url: str) -> list[dict[str, Any]]:
    """Return the run's images: index, t_s, lat, lon, heading_deg (compass), format, url."""
    items = local_images(path, run)
    frame = LocalFrame(run.info.origin_lat, run.info.origin_lon)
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
        if items:
            if not 0 <= n < len(items):
                raise ApiError(404, f"the run has no image {n} (it has {len(items)})")
            _name, media_type, data = f.attachment_at(f.contents.images[items[n]["name"]])
            return media_type, data
        logged = _logged_images(f)
    if not 0 <= n < len(logged):
        raise ApiError(404, f"the run has no image {n} (it has {len(logged)})")
    _t, fmt, data = logged[n]
    return media_type_of(fmt), data
