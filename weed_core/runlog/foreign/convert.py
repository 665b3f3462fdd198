"""Detect a log's container, read ROS logs into a track, and record that track as a run.

An imported ROS log becomes one of our MCAP logs (the web app then reads, views and replays it
like any run), written through the same :class:`~weed_core.runlog.McapRecorder` the simulator
uses; ``weed replay`` feeds a :class:`~weed_core.sim.recorder.MemoryRecorder` instead. What is
kept: the fused track (as ``/robot/pose``), the fixes, IMU yaw and gyro (as ``/compass``),
ranges (as ``/sonar``), camera frames at the image times (pose and field of view; the pictures
themselves are not copied), and a ``mission_start`` event that lists the topics read.
"""

from __future__ import annotations

import json
import math
import shutil
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from weed_core.robot.config import RobotConfig
from weed_core.runlog.errors import RunLogError
from weed_core.runlog.foreign import rosbag2, safezip, sources
from weed_core.runlog.foreign.fuse import Track, fuse
from weed_core.runlog.foreign.sources import Collected
from weed_core.runlog.mcap_read import MAX_FILE_BYTES
from weed_core.runlog.mcap_records import IMAGE_PREFIX
from weed_core.runlog.writer import McapRecorder
from weed_core.sim.recorder import (
    CameraFrame,
    CompassReading,
    Event,
    GpsFix,
    Recorder,
    RunHeader,
    SonarReading,
    StateSample,
)

META_IMAGES = "weed.images"  # metadata: {"json": [{name, t_s, x_m, y_m, yaw_rad, format}]}
MAX_STATE_HZ = 20.0  # odometry at 100 Hz is thinned to this rate for the run's states [Hz]
_NAN3 = (math.nan,) * 3
_NAN6 = (math.nan,) * 6


@dataclass
class ImportNotes:
    """What an import read and how: shown to the user and kept in the run's ``weed.run`` extra."""

    container: str
    topics: dict[str, tuple[str, int]]
    chosen: dict[str, list[str]]
    anchor: dict[str, Any]
    counts: dict[str, int] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)  # topics skipped and why, typestore used
    typestore: str | None = None  # the rosbags typestore of a bag without definitions

    def as_dict(self) -> dict[str, Any]:
        """Return the notes as JSON-ready data."""
        return {
            "container": self.container,
            "topics": {t: {"type": a, "count": n} for t, (a, n) in sorted(self.topics.items())},
            "chosen": self.chosen,
            "anchor": self.anchor,
            "counts": self.counts,
            "notes": self.notes,
            "typestore": self.typestore,
        }


def media_type(fmt: str) -> str:
    """Return the media type of a CompressedImage ``format`` ("jpeg", "bgr8; jpeg compressed")."""
    f = fmt.lower()
    for key, mt in (("jpeg", "image/jpeg"), ("jpg", "image/jpeg"), ("png", "image/png")):
        if key in f:
            return mt
    return "image/webp" if "webp" in f else "application/octet-stream"


def detect(path: str | Path) -> str:
    """Return ``mcap``, ``ros2-mcap``, ``zip``, ``sqlite``, ``ros1-bag``, ``folder`` or ``unknown``.

    ``folder``: a directory (read as a rosbag2 bag folder).
    """
    if Path(path).is_dir():
        return "folder"
    with open(path, "rb") as f:
        head = f.read(16)
    if head.startswith(b"\x89MCAP0\r\n"):
        from weed_core.runlog.mcap_read import McapFile

        with McapFile(path) as m:
            encodings = {ch.message_encoding for ch in m.contents.channels.values()}
        return "ros2-mcap" if "cdr" in encodings else "mcap"
    if head.startswith(b"PK\x03\x04") or head.startswith(b"PK\x05\x06"):
        return "zip"
    if head.startswith(b"SQLite format 3\x00"):
        return "sqlite"
    if head.startswith(b"#ROSBAG V2.0"):
        return "ros1-bag"
    return "unknown"


def read_foreign(
    path: str | Path,
    *,
    topics: dict[str, str] | None = None,
    origin: tuple[float, float] | None = None,
    metadata_yaml: str | None = None,
    shown: str | None = None,
    work_dir: Path | None = None,
    max_bytes: int = MAX_FILE_BYTES,
    typestore: str | None = None,
) -> tuple[Track, Collected]:
    """Read a ROS log (any container :func:`detect` knows but ``mcap``) into a track.

    ``topics`` maps roles to topics the user chose; ``origin`` (lat, lon) places a log without
    fixes; ``metadata_yaml`` is the ``metadata.yaml`` of an uploaded ``.db3``; ``shown`` is the
    name errors use for the file (an upload's own name, never the server's path); ``work_dir``
    is where a zip or a ``.db3`` is unpacked (a temporary folder by default); ``typestore``
    (a rosbags store name, ``ros2_humble``) decodes a bag that stores no message definitions
    (default: the distro its metadata names, else the newest LTS).
    """
    path = Path(path)
    shown = shown or path.name
    wanted = topics or {}
    kind = detect(path)
    if kind == "ros2-mcap":
        got = sources.ros2_mcap_files([str(path)], shown, wanted, max_bytes, typestore)
    elif kind in ("zip", "sqlite", "ros1-bag", "folder"):
        tmp = Path(tempfile.mkdtemp(prefix="weed-bag-", dir=work_dir))
        try:
            got = _read_unpacked(
                kind, path, shown, tmp, wanted, metadata_yaml, max_bytes, typestore
            )
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    elif kind == "mcap":
        from weed_core.runlog.mcap_read import McapFile

        with McapFile(path, max_bytes=max_bytes) as m:
            found = m.contents.found()
        raise RunLogError(
            shown,
            f"an MCAP log without ROS messages (no cdr channel): read it with read_run; {found}",
        )
    else:
        raise RunLogError(
            shown,
            "not a log this reader knows (MCAP, a zip of a rosbag2 folder, a rosbag2 "
            ".db3 with its metadata.yaml, or a ROS 1 .bag)",
        )
    sources.require_track(shown, got)
    return fuse(shown, got, origin), got


def _read_unpacked(
    kind: str,
    path: Path,
    shown: str,
    tmp: Path,
    wanted: dict[str, str],
    metadata_yaml: str | None,
    max_bytes: int,
    typestore: str | None,
) -> Collected:
    if kind == "ros1-bag":
        link = tmp / "log.bag"  # rosbags tells ROS 1 from ROS 2 by the .bag suffix
        link.symlink_to(path.resolve())
        return sources.rosbags_log(link, shown, wanted, "ros1-bag", typestore=typestore)
    if kind == "folder":
        return rosbag2.read_folder(shown, path, wanted, max_bytes, tmp, typestore)
    if kind == "sqlite":
        if not metadata_yaml:
            raise RunLogError(
                shown,
                "a rosbag2 .db3 needs its metadata.yaml: upload it too (the metadata "
                "field), or upload a zip of the whole bag folder",
            )
        names = rosbag2.parse_metadata(shown, metadata_yaml).files
        if len(names) > 1:
            raise RunLogError(
                shown,
                f"metadata.yaml lists {len(names)} files ({', '.join(names[:5])}"
                f"{', ...' if len(names) > 5 else ''}): a split bag is read whole, so upload "
                "a zip of its folder",
            )
        folder = tmp / "bag"
        folder.mkdir()
        (folder / "metadata.yaml").write_text(metadata_yaml)
        (folder / names[0]).symlink_to(path.resolve())
        return rosbag2.read_folder(shown, folder, wanted, max_bytes, tmp, typestore)
    safezip.unpack(shown, path, tmp / "zip", max_total_bytes=max_bytes)
    meta = sorted((tmp / "zip").rglob("metadata.yaml"), key=lambda p: len(p.parts))
    if not meta:
        inside = sorted(str(p.relative_to(tmp / "zip")) for p in (tmp / "zip").rglob("*"))[:10]
        raise RunLogError(
            shown,
            f"the zip holds no rosbag2 metadata.yaml (found: {', '.join(inside) or 'nothing'})",
        )
    return rosbag2.read_folder(shown, meta[0].parent, wanted, max_bytes, tmp, typestore)


def _states(track: Track) -> list[int]:
    """Return the indices of the track's samples kept at no more than MAX_STATE_HZ."""
    keep, last = [], -math.inf
    for i, t in enumerate(track.t_s.tolist()):
        if t - last >= 1.0 / MAX_STATE_HZ - 1e-9:
            keep.append(i)
            last = t
    return keep


def record_track(
    track: Track,
    got: Collected,
    rec: Recorder,
    *,
    mission: dict[str, Any] | None = None,
    source: str | None = None,
) -> ImportNotes:
    """Feed the track to ``rec`` (begin, samples in time order, end); return the notes."""
    cfg = RobotConfig()
    hfov = math.radians(cfg.camera.hfov_deg)
    notes = ImportNotes(got.container, got.topics, got.chosen, track.anchor.as_dict())
    notes.notes, notes.typestore = list(got.notes), got.typestore
    header = RunHeader(
        mission=mission if mission is not None else {},
        robot_config=cfg.model_dump(mode="json"),
        seed=-1,  # an imported log has no seed; the writer leaves it out
        origin_lat=track.frame.origin_lat,
        origin_lon=track.frame.origin_lon,
        source=source or got.container,
        extra={"import": notes.as_dict()},
    )
    items: list[tuple[float, int, Callable[[], None]]] = []
    idx = _states(track)
    for i in idx:
        s = StateSample(
            float(track.t_s[i]), float(track.x_m[i]), float(track.y_m[i]),
            float(track.yaw_rad[i]), math.nan, math.nan, math.nan, math.nan, math.nan,
            math.nan, _NAN3, _NAN3, _NAN6, _NAN6, math.nan, math.nan, math.nan, -1, "",
        )  # fmt: skip
        items.append((s.t_s, 0, partial(rec.state, s)))
    for t, lat, lon, x, y, sig in track.gps.tolist():
        fix = GpsFix(t, lat, lon, x, y, sig)
        items.append((t, 1, partial(rec.gps, fix)))
    for t, yaw, gyro in track.imu.tolist():
        if math.isfinite(yaw):
            c = CompassReading(t, yaw, gyro)
            items.append((t, 2, partial(rec.compass, c)))
    t0 = track.t0_ns
    for t_ns, index, r in got.ranges:
        rd = SonarReading((t_ns - t0) / 1e9, index % 6, 0.0, r if math.isfinite(r) else None)
        items.append((rd.t_s, 3, partial(rec.sonar, rd)))
    frames: list[dict[str, Any]] = []
    if len(track.t_s):
        for t_ns, fmt, data in got.images:
            t = (t_ns - t0) / 1e9
            x = float(np.interp(t, track.t_s, track.x_m))
            y = float(np.interp(t, track.t_s, track.y_m))
            yaw = float(np.interp(t, track.t_s, np.unwrap(track.yaw_rad)))
            fr = CameraFrame(t, x, y, yaw, hfov, math.nan, None, ())
            items.append((t, 4, partial(rec.camera, fr)))
            if data is not None and isinstance(rec, McapRecorder):
                name = f"{IMAGE_PREFIX}{len(frames):04d}"
                frames.append({"name": name, "t_s": t, "x_m": x, "y_m": y, "yaw_rad": yaw})
                frames[-1]["format"] = fmt
                items.append((t, 5, partial(rec.attach, name, media_type(fmt), data, t)))
    items.sort(key=lambda it: (it[0], it[1]))
    notes.counts = {
        "states": len(idx),
        "gps": len(track.gps),
        "compass": sum(1 for it in items if it[1] == 2),
        "ranges": len(got.ranges),
        "images": len(got.images),
        "images_kept": sum(1 for im in got.images if im[2] is not None),
    }
    rec.begin(header)
    used = "; ".join(f"{role}: {', '.join(ts)}" for role, ts in sorted(got.chosen.items()))
    label = sources.LABELS.get(got.container, got.container)
    text = f"imported from a {label}; topics read: {used or 'none'}"
    if notes.notes:
        text += "; " + "; ".join(notes.notes)
    rec.event(Event(0.0, "mission_start", text, data={"import": notes.as_dict()}))
    for _t, _order, emit in items:
        emit()
    if frames and isinstance(rec, McapRecorder):
        rec.metadata(META_IMAGES, {"json": json.dumps(frames)})
    rec.end({"status": "imported", "reason": got.container, "import": notes.as_dict()})
    return notes


def convert_log(
    path: str | Path, dest: str | Path, *, mission: dict[str, Any] | None = None, **kw: Any
) -> ImportNotes:
    """Read a ROS log (see :func:`read_foreign` for ``kw``) and write it to ``dest`` as our MCAP."""
    track, got = read_foreign(path, **kw)
    with McapRecorder(dest, background=False) as rec:
        return record_track(track, got, rec, mission=mission)


def load_log(path: str | Path, *, mission: dict[str, Any] | None = None, **kw: Any) -> Any:
    """Read any log :func:`detect` knows into RunData (ROS logs through a MemoryRecorder)."""
    from weed_core.runlog.data import from_memory
    from weed_core.runlog.reader import read_run
    from weed_core.sim.recorder import MemoryRecorder

    if detect(path) == "mcap":
        return read_run(path)
    track, got = read_foreign(path, **kw)
    mem = MemoryRecorder()
    record_track(track, got, mem, mission=mission)
    return from_memory(mem)
