"""Quick looks at a log without building arrays: what it holds (for uploads) and its events."""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from weed_core.runlog import topics as tp
from weed_core.runlog.decode import decoder_for
from weed_core.runlog.mcap_read import MAX_FILE_BYTES, McapFile
from weed_core.runlog.reader import event_dict, run_info


def summarize_log(path: str | Path, *, max_bytes: int = MAX_FILE_BYTES) -> dict[str, Any]:
    """Describe a log: duration, topics with schema and message count, source, mission.

    Returns a JSON-ready dict with ``duration_s``, ``message_count``, ``topics`` (topic ->
    ``{"schema", "encoding", "count"}``), ``source``, ``library``, ``has_mission``,
    ``has_summary``, ``has_gps``, ``has_pose``, ``indexed`` (summary section present),
    ``truncated`` (cut short, e.g. by a crash), ``chunk_count``, ``compression`` and
    ``size_bytes``. Raises RunLogError for anything unreadable.
    """
    with McapFile(path, max_bytes=max_bytes) as f:
        c = f.contents
        info, _t0 = run_info(f)
        counts: Counter[int] = Counter()
        if c.indexed and c.message_counts is not None:
            counts.update(c.message_counts)
            start, end = c.start_ns, c.end_ns
        else:
            start = end = None
            for ch, t_ns, _data in f.iter_messages():
                counts[ch.id] += 1
                start = t_ns if start is None else min(start, t_ns)
                end = t_ns if end is None else max(end, t_ns)
        topics: dict[str, dict[str, Any]] = {}
        for cid, ch in sorted(c.channels.items()):
            schema = c.schemas.get(ch.schema_id)
            topics[ch.topic] = {
                "schema": schema.name if schema else "",
                "encoding": ch.message_encoding,
                "count": topics.get(ch.topic, {}).get("count", 0) + counts.get(cid, 0),
            }
        schema_names = {t["schema"] for t in topics.values() if t["count"]}
        run = c.metadata.get(tp.META_RUN, {})
        return {
            "path": f.path,
            "size_bytes": f.size,
            "library": c.header_library,
            "source": (info.source if info else None) or run.get("source") or "robot",
            "duration_s": (end - start) / 1e9 if start is not None and end is not None else 0.0,
            "message_count": sum(counts.values()),
            "topics": topics,
            "has_mission": tp.ATTACH_MISSION in c.attachments,
            "has_summary": tp.META_SUMMARY in c.metadata,
            "has_pose": topics.get(tp.POSE, {}).get("count", 0) > 0,
            "has_gps": "foxglove.LocationFix" in schema_names,
            "indexed": c.indexed,
            "truncated": c.truncated,
            "chunk_count": len(c.chunks),
            "compression": sorted({k.compression or "none" for k in c.chunks}),
        }


def iter_events(
    path: str | Path,
    start_s: float | None = None,
    end_s: float | None = None,
    *,
    max_bytes: int = MAX_FILE_BYTES,
) -> Iterator[dict[str, Any]]:
    """Yield the events (``foxglove.Log`` messages) as dicts with t_s, kind, message, level, data.

    Only the chunks that hold events are decompressed.
    """
    with McapFile(path, max_bytes=max_bytes) as f:
        _info, t0 = run_info(f)
        lo = None if start_s is None else t0 + int(start_s * 1e9)
        hi = None if end_s is None else t0 + int(end_s * 1e9)
        log_topics = {
            ch.topic
            for ch in f.contents.channels.values()
            if (s := f.contents.schemas.get(ch.schema_id)) is not None and s.name == "foxglove.Log"
        } or {tp.EVENTS}
        decoders: dict[int, Any] = {}
        for ch, t_ns, data in f.iter_messages(log_topics, lo, hi):
            if ch.topic not in log_topics:
                continue
            if ch.id not in decoders:
                decoders[ch.id] = decoder_for(f.path, ch, f.contents.schemas.get(ch.schema_id))
            dec = decoders[ch.id]
            if dec is not None:
                yield event_dict((t_ns - t0) / 1e9, dec(data))
