"""read_run: an MCAP run log -> :class:`RunData`, streaming, with time-window reads.

One pass over the chunks: each chunk is decompressed, its wanted messages are sorted by channel
(:meth:`McapFile.iter_batches`), and each channel's messages are decoded and turned into rows
together (:mod:`weed_core.runlog.rows`), then appended to compact ``array`` columns. Memory is
that of the resulting arrays plus one chunk. A time window decompresses only the chunks whose
index overlaps it. The message-by-message path (``_read(..., batched=False)``) gives the same
RunData; it reads files whose messages lie outside chunks, and the tests compare the two. Logs
that hold only GPS fixes (and perhaps a compass) become a track in the local frame; see
:mod:`weed_core.runlog.gps_only`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from weed_core.runlog import rows, typed
from weed_core.runlog import topics as tp
from weed_core.runlog.accumulate import Columns, build_state, sort_by_time
from weed_core.runlog.data import RunData, RunInfo
from weed_core.runlog.decode import BatchDecoder, Decoder, batch_decoder_for, decoder_for, num
from weed_core.runlog.errors import EmptyLogError
from weed_core.runlog.gps_only import gps_track
from weed_core.runlog.mcap_read import MAX_FILE_BYTES, Batch, Group, McapFile, Window
from weed_core.runlog.mcap_records import ChannelInfo
from weed_core.runlog.rows import RowFn, RowsFn
from weed_core.runlog.runinfo import event_dict, is_gps_channel, run_info

__all__ = ["RUN_TOPICS", "event_dict", "read_run", "run_info"]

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
RUN_TOPICS = _READ_TOPICS | {tp.GPS}  # what read_run's ``topics`` may name (GPS: every GPS channel)


class _Topic(NamedTuple):
    """How a topic of plain float rows is read: row width, one message, a batch."""

    width: int
    row: RowFn
    rows: RowsFn


_ROWS = {
    tp.POSE: _Topic(6, rows.pose_row, rows.pose_rows),
    tp.POSE_ESTIMATE: _Topic(6, rows.pose_row, rows.pose_rows),
    tp.MODULES: _Topic(6, rows.modules_row, rows.modules_rows),
    tp.WHEELS: _Topic(10, rows.wheels_row, rows.wheels_rows),
    tp.DRIVERS: _Topic(8, rows.drivers_row, rows.drivers_rows),
    tp.COMPASS: _Topic(2, rows.compass_row, rows.compass_rows),
    tp.SONAR: _Topic(3, rows.sonar_row, rows.sonar_rows),
}


class _Reader:
    """Dispatch decoded messages of one file into columns."""

    def __init__(self, f: McapFile, t0_ns: int, topics: frozenset[str] = RUN_TOPICS) -> None:
        self.f, self.t0, self.topics = f, t0_ns, topics
        self.cols: dict[str, Columns] = {}
        self.gps: dict[int, Columns] = {}
        self.decoders: dict[int, Decoder | None] = {}
        self.batch_decoders: dict[int, BatchDecoder | None] = {}
        self.frame_scan_id: list[str | None] = []
        self.frame_targets: list[tuple[str, ...]] = []
        self.events: list[dict[str, Any]] = []
        self.modes: list[str] = []
        self.relevant: dict[int, bool] = {}
        self.gps_channels: dict[int, bool] = {}

    def col(self, name: str, width: int) -> Columns:
        c = self.cols.get(name)
        if c is None:
            c = self.cols[name] = Columns(width)
        return c

    def gps_cols(self, ch: ChannelInfo) -> Columns:
        c = self.gps.get(ch.id)
        if c is None:
            c = self.gps[ch.id] = Columns(4)
        return c

    def decoder(self, ch: ChannelInfo) -> Decoder | None:
        if ch.id not in self.decoders:
            schema = self.f.contents.schemas.get(ch.schema_id)
            self.decoders[ch.id] = decoder_for(self.f.path, ch, schema)
        return self.decoders[ch.id]

    def batch_decoder(self, ch: ChannelInfo) -> BatchDecoder | None:
        if ch.id not in self.batch_decoders:
            schema = self.f.contents.schemas.get(ch.schema_id)
            self.batch_decoders[ch.id] = batch_decoder_for(self.f.path, ch, schema)
        return self.batch_decoders[ch.id]

    def struct_decoding(self, ch: ChannelInfo) -> typed.Typed | None:
        """Return the struct decoding of a JSON channel of a known shape (else None)."""
        if ch.message_encoding != "json":
            return None
        fast = typed.TOPICS.get(ch.topic)
        if fast is None and ch.topic not in _READ_TOPICS and self.is_gps(ch):
            fast = typed.FIX
        return fast

    def is_gps(self, ch: ChannelInfo) -> bool:
        """Tell (once per channel) whether the channel may hold GPS fixes (``is_gps_channel``)."""
        hit = self.gps_channels.get(ch.id)
        if hit is None:
            hit = self.gps_channels[ch.id] = is_gps_channel(
                ch, self.f.contents.schemas.get(ch.schema_id)
            )
        return hit

    def wanted(self, ch: ChannelInfo) -> bool:
        """Tell whether a channel feeds RunData (so /tf and foreign topics are not decoded)."""
        w = self.relevant.get(ch.id)
        if w is None:
            if ch.topic in _READ_TOPICS:
                w = ch.topic in self.topics
            else:
                w = tp.GPS in self.topics and self.is_gps(ch)
            self.relevant[ch.id] = w
        return w

    def add(self, ch: ChannelInfo, t_ns: int, data: bytes) -> None:
        """Add one message."""
        if not self.wanted(ch):
            return
        dec = self.decoder(ch)
        if dec is not None:
            self._add_decoded(ch, t_ns - self.t0, dec(data))

    def add_group(self, g: Group) -> None:
        """Add a chunk's messages of one channel: the same columns as :meth:`add` on each."""
        ch = g.channel
        t0 = self.t0
        times = [t - t0 for t in g.times] if t0 else g.times
        fast = self.struct_decoding(ch)
        if fast is not None:  # JSON of a known shape: straight into structs, then rows
            values = typed.rows(fast, g.payloads)
            if values is not None:
                if fast is typed.FIX:
                    self.gps_cols(ch).extend(times, values)
                else:
                    self.col(ch.topic, _ROWS[ch.topic].width).extend(times, values)
                return
        dec = self.batch_decoder(ch)
        if dec is None:
            return
        ms = dec(g.payloads)
        spec = _ROWS.get(ch.topic)
        if spec is not None:
            cols = self.col(ch.topic, spec.width)
            values = spec.rows(ms)
            if values is not None:
                cols.extend(times, values)
                return
        elif ch.topic not in _READ_TOPICS and self.is_gps(ch):
            values = rows.fix_rows(ms)
            if values is not None:
                self.gps_cols(ch).extend(times, values)
                return
        for t, m in zip(times, ms, strict=True):  # irregular messages, and the rare topics
            self._add_decoded(ch, t, m)

    def _add_decoded(self, ch: ChannelInfo, t: int, m: dict[str, Any]) -> None:
        topic = ch.topic
        spec = _ROWS.get(topic)
        if spec is not None:
            self.col(topic, spec.width).add(t, spec.row(m))
        elif topic == tp.STATUS:
            self.col(topic, 1).add(t, [num(m.get("route_index"))])
            self.modes.append(str(m.get("mode", "")))
        elif topic == tp.CAMERA:
            pose = m.get("pose")
            pose = pose if isinstance(pose, dict) else {}
            row = [num(pose.get(k)) for k in ("x_m", "y_m", "yaw_rad")]
            self.col(topic, 5).add(t, [*row, num(m.get("hfov_rad")), num(m.get("range_m"))])
            scan = m.get("scan_id")
            self.frame_scan_id.append(scan if isinstance(scan, str) else None)
            targets = m.get("targets")
            self.frame_targets.append(
                tuple(str(x) for x in targets) if isinstance(targets, list) else ()
            )
        elif topic == tp.EVENTS:
            self.events.append(event_dict(t / _NS, m))
        elif self.is_gps(ch):
            fix = rows.fix_row(m)
            if fix is not None:
                self.gps_cols(ch).add(t, fix)


def _window(t0: int, start_s: float | None, end_s: float | None) -> tuple[int | None, int | None]:
    lo = None if start_s is None else t0 + max(0, math.floor(start_s * _NS))
    hi = None if end_s is None else t0 + max(0, math.ceil(end_s * _NS))
    return lo, hi


def read_run(
    path: str | Path,
    start_s: float | None = None,
    end_s: float | None = None,
    *,
    topics: Iterable[str] | None = None,
    max_bytes: int = MAX_FILE_BYTES,
) -> RunData:
    """Read a run log into arrays, optionally only the samples with ``start_s <= t_s <= end_s``.

    Times are seconds since mission start (for a log without our ``weed.run`` record: since its
    first message). ``topics`` (default: all of :data:`RUN_TOPICS`) reads only those topics;
    the fields of the others come back as from a log without them (NaN, -1 or empty). The pose,
    the time base of the state arrays, is always read, and so are the GPS fixes and compass of
    a log that may hold no pose (they are its track). Raises
    :class:`~weed_core.runlog.errors.RunLogError` for anything unreadable, ValueError for a
    topic it does not read.
    """
    return _read(path, start_s, end_s, topics=topics, max_bytes=max_bytes)


def _read(
    path: str | Path,
    start_s: float | None = None,
    end_s: float | None = None,
    *,
    topics: Iterable[str] | None = None,
    max_bytes: int = MAX_FILE_BYTES,
    batched: bool = True,
) -> RunData:
    """Read as :func:`read_run` does; ``batched=False`` decodes message by message."""
    if start_s is not None and end_s is not None and end_s < start_s:
        raise ValueError(f"end_s ({end_s}) is before start_s ({start_s})")
    asked = RUN_TOPICS if topics is None else frozenset(topics)
    if not asked <= RUN_TOPICS:
        unknown = ", ".join(sorted(asked - RUN_TOPICS))
        raise ValueError(f"read_run reads no topic {unknown} (it reads {sorted(RUN_TOPICS)})")
    with McapFile(path, max_bytes=max_bytes) as f:
        info, t0 = run_info(f)
        lo, hi = _window(t0, start_s, end_s)
        wanted = asked | {tp.POSE}
        if not _holds_poses(f):
            wanted |= {tp.GPS, tp.COMPASS}
        r = _Reader(f, t0, wanted)
        if batched and not f.contents.loose_messages:
            _read_batches(f, r, lo, hi)
        else:
            _read_messages(f, r, lo, hi)
        if info is None:
            info = _origin_from_gps(f, t0)
        return _assemble(f.path, r, info)


def _holds_poses(f: McapFile) -> bool:
    """Tell whether the file's index says it holds ``/robot/pose`` messages."""
    c = f.contents
    if not c.indexed or c.message_counts is None:
        return False  # unknown: a crashed log, or no statistics
    return any(
        ch.topic == tp.POSE and c.message_counts.get(cid, 0) > 0 for cid, ch in c.channels.items()
    )


_SLOW = frozenset({tp.POSE_ESTIMATE, tp.TF, tp.WHEELS, tp.DRIVERS})


def _slow_from(lo: int | None) -> int | None:
    """Return where to start reading the slow state topics: their last value before ``lo``."""
    return None if lo is None else max(0, lo - tp.SLOW_STATE_HOLD_NS)


def _read_batches(f: McapFile, r: _Reader, lo: int | None, hi: int | None) -> None:
    """Read the wanted messages chunk by chunk, a channel's messages of a chunk at once."""
    lo_, hi_ = -1 if lo is None else lo, 2**64 if hi is None else hi
    # the status is written on change and repeated in each chunk: read it from a little
    # before the window to know its value at the window's start; so for the slow topics
    status_from = _status_from(f, lo)
    status_lo = -1 if status_from is None else status_from
    slow_from = _slow_from(lo)
    slow_lo = -1 if slow_from is None else slow_from

    def select(ch: ChannelInfo) -> Window | None:
        if not r.wanted(ch):
            return None
        if ch.topic == tp.STATUS:
            return (status_lo, hi_)
        return (slow_lo, hi_) if ch.topic in _SLOW else (lo_, hi_)

    for batch in f.iter_batches(select, min(lo_, status_lo, slow_lo), hi_):
        topics = [g.channel.topic for g in batch.groups]
        if len(set(topics)) == len(topics):
            for g in batch.groups:
                r.add_group(g)
        else:
            _add_in_file_order(f, r, batch, select)


def _add_in_file_order(
    f: McapFile, r: _Reader, batch: Batch, window: Callable[[ChannelInfo], Window | None]
) -> None:
    """Add a chunk message by message: two channels share a topic, so file order matters."""
    for ch, t_ns, data in f.batch_messages(batch):
        w = window(ch)
        if w is not None and w[0] <= t_ns <= w[1]:
            r.add(ch, t_ns, data)


def _read_messages(f: McapFile, r: _Reader, lo: int | None, hi: int | None) -> None:
    """Read the wanted messages one by one (the reference for :func:`_read_batches`)."""
    topics: set[str] | None = None
    if f.contents.indexed:  # the channels are known: leave chunks of other topics unread
        topics = {ch.topic for ch in f.contents.channels.values() if r.wanted(ch)}
        topics.discard(tp.STATUS)
    for ch, t_ns, data in f.iter_messages(topics, _slow_from(lo), hi):
        if ch.topic != tp.STATUS and (lo is None or t_ns >= lo or ch.topic in _SLOW):
            r.add(ch, t_ns, data)
    for ch, t_ns, data in f.iter_messages({tp.STATUS}, _status_from(f, lo), hi):
        if ch.topic == tp.STATUS:
            r.add(ch, t_ns, data)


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


def _origin_from_gps(f: McapFile, t0: int) -> RunInfo:
    """Take the first fix of the whole file as origin (the same whatever the window)."""
    probe = _Reader(f, t0)
    for ch, t_ns, data in f.iter_messages(None, None, None):
        if ch.topic != tp.EVENTS and probe.is_gps(ch):
            probe.add(ch, t_ns, data)
            if probe.gps:
                break
    if not probe.gps:
        raise EmptyLogError(
            f.path,
            "no origin (no weed.run record, no mission, no GPS fix: no foxglove.LocationFix "
            f"nor JSON or protobuf with latitude and longitude); {f.contents.found()}",
        )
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
    pose = r.col(tp.POSE, 6)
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
