"""read_run: an MCAP run log -> :class:`RunData`, streaming, with time-window reads.

Messages are decoded one at a time into compact ``array`` columns (no list of message objects),
so memory is the size of the resulting arrays. A time window decompresses only the chunks whose
index overlaps it. Logs that hold only GPS fixes (and perhaps a compass) become a track in the
local frame; see :mod:`weed_core.runlog.gps_only`.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from weed_core.runlog import topics as tp
from weed_core.runlog.accumulate import Columns, build_state, sort_by_time
from weed_core.runlog.data import RunData, RunInfo
from weed_core.runlog.decode import Decoder, decoder_for, num, nums, yaw_of
from weed_core.runlog.errors import EmptyLogError, RunLogError
from weed_core.runlog.gps_only import gps_track
from weed_core.runlog.mcap_read import MAX_FILE_BYTES, McapFile
from weed_core.runlog.mcap_records import ChannelInfo

_NS = 1e9
_READ_TOPICS = frozenset(
    {
        tp.POSE,
        tp.POSE_ESTIMATE,
        tp.MODULES,
        tp.WHEELS,
        tp.DRIVERS,
        tp.STATUS,
        tp.COMPASS,
        tp.SONAR,
        tp.CAMERA,
        tp.EVENTS,
    }
)


def _json_attachment(f: McapFile, name: str) -> dict[str, Any] | None:
    item = f.contents.attachments.get(name)
    if item is None:
        return None
    try:
        value = json.loads(item[1])
    except ValueError as exc:
        raise RunLogError(f.path, f"attachment {name} is not JSON: {exc}") from exc
    return value if isinstance(value, dict) else None


def run_info(f: McapFile) -> tuple[RunInfo | None, int]:
    """Return the log's RunInfo (None when the origin must come from GPS) and its t0 in ns."""
    c = f.contents
    run = c.metadata.get(tp.META_RUN, {})
    mission = _json_attachment(f, tp.ATTACH_MISSION)
    robot = _json_attachment(f, tp.ATTACH_ROBOT)
    summary: dict[str, Any] | None = None
    if tp.META_SUMMARY in c.metadata:
        try:
            summary = json.loads(c.metadata[tp.META_SUMMARY].get("json", "null"))
        except ValueError as exc:
            raise RunLogError(f.path, f"metadata {tp.META_SUMMARY} is not JSON: {exc}") from exc
    # our logs count from mission start; others from their first message
    first = c.start_ns if c.start_ns is not None else 0
    t0 = int(run["t0_ns"]) if run.get("t0_ns", "").isdigit() else first
    lat, lon = num(run.get("origin_lat")), num(run.get("origin_lon"))
    if not (math.isfinite(lat) and math.isfinite(lon)) and mission is not None:
        origin = mission.get("origin")
        if isinstance(origin, dict):
            lat, lon = num(origin.get("lat")), num(origin.get("lon"))
    seed = run.get("seed")
    source = run.get("source") or "robot"
    if not (math.isfinite(lat) and math.isfinite(lon)):
        return None, t0
    info = RunInfo(
        origin_lat=lat,
        origin_lon=lon,
        source=source,
        seed=int(seed) if seed is not None and seed.lstrip("-").isdigit() else None,
        mission=mission,
        robot_config=robot,
        summary=summary,
    )
    return info, t0


def _is_gps(channel: ChannelInfo, schema_name: str | None) -> bool:
    if schema_name == "foxglove.LocationFix":
        return True
    # schemaless JSON on a GPS-sounding topic: decided per message (needs latitude/longitude)
    return schema_name is None and channel.message_encoding == "json" and channel.schema_id == 0


class _Reader:
    """Dispatch decoded messages of one file into columns."""

    def __init__(self, f: McapFile, t0_ns: int) -> None:
        self.f, self.t0 = f, t0_ns
        self.cols: dict[str, Columns] = {}
        self.gps: dict[int, Columns] = {}
        self.decoders: dict[int, Decoder | None] = {}
        self.frame_scan_id: list[str | None] = []
        self.frame_targets: list[tuple[str, ...]] = []
        self.events: list[dict[str, Any]] = []
        self.modes: list[str] = []
        self.relevant: dict[int, bool] = {}

    def col(self, name: str, width: int) -> Columns:
        c = self.cols.get(name)
        if c is None:
            c = self.cols[name] = Columns(width)
        return c

    def decoder(self, ch: ChannelInfo) -> Decoder | None:
        if ch.id not in self.decoders:
            schema = self.f.contents.schemas.get(ch.schema_id)
            self.decoders[ch.id] = decoder_for(self.f.path, ch, schema)
        return self.decoders[ch.id]

    def schema_name(self, ch: ChannelInfo) -> str | None:
        s = self.f.contents.schemas.get(ch.schema_id)
        return s.name if s is not None else None

    def wanted(self, ch: ChannelInfo) -> bool:
        """Tell whether a channel feeds RunData (so /tf and foreign topics are not decoded)."""
        w = self.relevant.get(ch.id)
        if w is None:
            w = self.relevant[ch.id] = ch.topic in _READ_TOPICS or _is_gps(ch, self.schema_name(ch))
        return w

    def add(self, ch: ChannelInfo, t_ns: int, data: bytes) -> None:
        if not self.wanted(ch):
            return
        dec = self.decoder(ch)
        if dec is None:
            return
        m = dec(data)
        topic = ch.topic
        t = t_ns - self.t0
        if topic in (tp.POSE, tp.POSE_ESTIMATE):
            self.col(topic, 3).add(t, yaw_of(m.get("pose")))
        elif topic == tp.MODULES:
            self.col(topic, 6).add(
                t, nums(m.get("angles_rad"), 3) + nums(m.get("target_angles_rad"), 3)
            )
        elif topic == tp.WHEELS:
            row = nums(m.get("speeds_mps"), 6)
            row += [num(m.get(k)) for k in ("vx_mps", "vy_mps", "w_radps", "slip_mps")]
            self.col(topic, 10).add(t, row)
        elif topic == tp.DRIVERS:
            row = nums(m.get("temps_c"), 6)
            self.col(topic, 8).add(
                t, [*row, num(m.get("derate_factor")), num(m.get("speed_scale_k"))]
            )
        elif topic == tp.STATUS:
            self.col(topic, 1).add(t, [num(m.get("route_index"))])
            self.modes.append(str(m.get("mode", "")))
        elif topic == tp.COMPASS:
            self.col(topic, 2).add(t, [num(m.get("yaw_rad")), num(m.get("gyro_radps"))])
        elif topic == tp.SONAR:
            row = [num(m.get("index")), num(m.get("bearing_body_rad")), num(m.get("range_m"))]
            self.col(topic, 3).add(t, row)
        elif topic == tp.CAMERA:
            pose = m.get("pose") or {}
            row = [num(pose.get(k)) for k in ("x_m", "y_m", "yaw_rad")]
            self.col(topic, 5).add(t, [*row, num(m.get("hfov_rad")), num(m.get("range_m"))])
            scan = m.get("scan_id")
            self.frame_scan_id.append(scan if isinstance(scan, str) else None)
            self.frame_targets.append(tuple(str(x) for x in m.get("targets") or ()))
        elif topic == tp.EVENTS:
            self.events.append(event_dict(t / _NS, m))
        elif _is_gps(ch, self.schema_name(ch)) and "latitude" in m and "longitude" in m:
            cols = self.gps.get(ch.id)
            if cols is None:
                cols = self.gps[ch.id] = Columns(4)
            cols.add(t, _fix_row(m))


_COV_TYPES = {"UNKNOWN": 0, "APPROXIMATED": 1, "DIAGONAL_KNOWN": 2, "KNOWN": 3}


def _fix_row(m: dict[str, Any]) -> list[float]:
    """Return [lat, lon, sigma_m, heading_rad] of a LocationFix dict (NaN where unknown)."""
    kind = m.get("position_covariance_type", 0)
    kind_n = _COV_TYPES.get(kind, 0) if isinstance(kind, str) else num(kind)
    cov = m.get("position_covariance")
    sigma = math.nan
    if kind_n > 0 and isinstance(cov, list) and cov:
        var = num(cov[0])
        sigma = math.sqrt(var) if var >= 0 else math.nan
    heading = num(m.get("heading")) if "heading" in m else math.nan
    return [num(m["latitude"]), num(m["longitude"]), sigma, heading]


def event_dict(t_s: float, m: dict[str, Any]) -> dict[str, Any]:
    """Build an event dict from a foxglove.Log message (kind in name, data on the last line)."""
    text = str(m.get("message", ""))
    data: dict[str, Any] = {}
    head, sep, last = text.rpartition("\n")
    if sep:
        try:
            parsed = json.loads(last)
        except ValueError:
            parsed = None
        if isinstance(parsed, dict):
            text, data = head, parsed
    level = m.get("level", 0)
    levels = {"UNKNOWN": 0, "DEBUG": 1, "INFO": 2, "WARNING": 3, "ERROR": 4, "FATAL": 5}
    lvl = (
        levels.get(level, 0)
        if isinstance(level, str)
        else int(num(level) if level is not None else 0)
    )
    return {"t_s": t_s, "kind": str(m.get("name", "")), "message": text, "level": lvl, "data": data}


def _window(t0: int, start_s: float | None, end_s: float | None) -> tuple[int | None, int | None]:
    lo = None if start_s is None else t0 + max(0, math.floor(start_s * _NS))
    hi = None if end_s is None else t0 + max(0, math.ceil(end_s * _NS))
    return lo, hi


def read_run(
    path: str | Path,
    start_s: float | None = None,
    end_s: float | None = None,
    *,
    max_bytes: int = MAX_FILE_BYTES,
) -> RunData:
    """Read a run log into arrays, optionally only the samples with ``start_s <= t_s <= end_s``.

    Times are seconds since mission start (for a log without our ``weed.run`` record: since its
    first message). Raises :class:`~weed_core.runlog.errors.RunLogError` for anything unreadable.
    """
    if start_s is not None and end_s is not None and end_s < start_s:
        raise ValueError(f"end_s ({end_s}) is before start_s ({start_s})")
    with McapFile(path, max_bytes=max_bytes) as f:
        info, t0 = run_info(f)
        lo, hi = _window(t0, start_s, end_s)
        r = _Reader(f, t0)
        topics: set[str] | None = None
        if f.contents.indexed:  # the channels are known: leave chunks of other topics unread
            topics = {ch.topic for ch in f.contents.channels.values() if r.wanted(ch)}
            topics.discard(tp.STATUS)
        for ch, t_ns, data in f.iter_messages(topics, lo, hi):
            if ch.topic != tp.STATUS:
                r.add(ch, t_ns, data)
        # the status is written on change and repeated in each chunk: read it from a little
        # before the window to know its value at the window's start
        for ch, t_ns, data in f.iter_messages({tp.STATUS}, _status_from(f, lo), hi):
            if ch.topic == tp.STATUS:
                r.add(ch, t_ns, data)
        if info is None:
            info = _origin_from_gps(f, r, t0)
        return _assemble(f.path, r, info)


def _status_from(f: McapFile, lo: int | None) -> int | None:
    """Return where to start reading the status so its value at ``lo`` is known.

    The recorder repeats the status at the first state of every chunk; the chunk before the one
    holding ``lo`` therefore has a status at or before ``lo`` (older logs: read from the start).
    """
    c = f.contents
    ids = {ch.id for ch in c.channels.values() if ch.topic == tp.STATUS}
    version = c.metadata.get(tp.META_RUN, {}).get("format_version", "0")
    if lo is None or not c.indexed or not ids or not version.isdigit() or int(version) < 2:
        return None
    starts = [k.start_ns for k in c.chunks if k.channels and ids & k.channels and k.start_ns <= lo]
    return sorted(starts)[-2] if len(starts) >= 2 else None


def _origin_from_gps(f: McapFile, r: _Reader, t0: int) -> RunInfo:
    """Take the first fix of the whole file as origin (the same whatever the window)."""
    probe = _Reader(f, t0)
    for ch, t_ns, data in f.iter_messages(None, None, None):
        if ch.topic != tp.EVENTS and _is_gps(ch, probe.schema_name(ch)):
            probe.add(ch, t_ns, data)
            if probe.gps:
                break
    if not probe.gps:
        raise EmptyLogError(f.path, "no origin (no weed.run record, no mission, no GPS fix)")
    first = next(iter(probe.gps.values()))
    lat, lon = first.values[0], first.values[1]
    return RunInfo(origin_lat=lat, origin_lon=lon, source="robot")


def _assemble(path: str, r: _Reader, info: RunInfo) -> RunData:
    gps = _pick_gps(r)
    comp_t, comp = sort_by_time(r.col(tp.COMPASS, 2))
    if not len(comp_t) and gps is not None:
        gt, gv = sort_by_time(gps)
        ok = np.isfinite(gv[:, 3])
        comp_t = gt[ok]
        comp = np.column_stack([np.pi / 2 - gv[ok, 3], np.full(ok.sum(), np.nan)])
    gps_t, gv = sort_by_time(gps if gps is not None else Columns(4))
    son_t, son = sort_by_time(r.col(tp.SONAR, 3))
    cam = r.col(tp.CAMERA, 5)
    order = np.argsort(np.asarray(cam.t, dtype=np.int64), kind="stable")
    cam_t, cv = sort_by_time(cam)
    from weed_core.geo import LocalFrame

    frame = LocalFrame(info.origin_lat, info.origin_lon)
    gx, gy = frame.to_local_array(gv[:, 0], gv[:, 1])
    pose = r.col(tp.POSE, 3)
    if len(pose.t):
        state = build_state(r.cols, r.cols.get(tp.STATUS), r.modes)
    elif len(gps_t):
        state = gps_track(gps_t, gx, gy, comp_t, comp[:, 0])
    else:
        raise EmptyLogError(path, "neither a pose topic nor GPS fixes")
    events = sorted(r.events, key=lambda e: e["t_s"])
    return RunData(
        info=info,
        **state,
        gps_t_s=gps_t,
        gps_lat=gv[:, 0].copy(),
        gps_lon=gv[:, 1].copy(),
        gps_x_m=gx,
        gps_y_m=gy,
        compass_t_s=comp_t,
        compass_yaw_rad=comp[:, 0].copy(),
        sonar_t_s=son_t,
        sonar_index=son[:, 0].astype(np.int64),
        sonar_range_m=son[:, 2].copy(),
        frame_t_s=cam_t,
        frame_x_m=cv[:, 0].copy(),
        frame_y_m=cv[:, 1].copy(),
        frame_yaw_rad=cv[:, 2].copy(),
        frame_hfov_rad=cv[:, 3].copy(),
        frame_range_m=cv[:, 4].copy(),
        frame_scan_id=[r.frame_scan_id[i] for i in order],
        frame_targets=[r.frame_targets[i] for i in order],
        events=events,
        gps_sigma_m=gv[:, 2].copy(),
        compass_gyro_radps=comp[:, 1].copy(),
        sonar_bearing_rad=son[:, 1].copy(),
    )


def _pick_gps(r: _Reader) -> Columns | None:
    """Choose one receiver: ``/gps/fix`` if present, else the channel with the most fixes."""
    if not r.gps:
        return None
    channels = r.f.contents.channels
    for cid, cols in r.gps.items():
        if channels[cid].topic == tp.GPS:
            return cols
    return max(r.gps.values(), key=lambda c: len(c.t))
