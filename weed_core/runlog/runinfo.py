"""What a run log says about itself: its run record, which channels hold GPS, its events.

Shared by :func:`~weed_core.runlog.read_run` and the quick looks of
:mod:`weed_core.runlog.overview`: the ``weed.run`` record and embedded mission give the origin
and t0; a channel holds GPS fixes by schema name or by shape; a ``foxglove.Log`` is an event.
"""

from __future__ import annotations

import json
import math
from typing import Any

from weed_core.runlog import topics as tp
from weed_core.runlog.data import RunInfo
from weed_core.runlog.decode import num
from weed_core.runlog.errors import RunLogError
from weed_core.runlog.mcap_read import McapFile
from weed_core.runlog.mcap_records import ChannelInfo, SchemaInfo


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


_NOT_GPS = frozenset(tp.TOPICS.values()) - {"foxglove.LocationFix"}


def is_gps_channel(channel: ChannelInfo, schema: SchemaInfo | None) -> bool:
    """Tell whether a channel may hold GPS fixes, by schema name or else by message shape.

    ``foxglove.LocationFix`` in any encoding; schemaless JSON, and JSON under a schema that is
    empty or whose properties include ``latitude`` and ``longitude`` (foxglove-sdk's
    ``foxglove.log(topic, dict)`` writes an empty ``jsonschema`` named ``schema-...``), decided
    per message (a message without both is skipped); protobuf whose message type has both.
    """
    name = schema.name if schema is not None else None
    if name == "foxglove.LocationFix":
        return True
    if name in _NOT_GPS:
        return False
    if channel.message_encoding == "json":
        if schema is None or channel.schema_id == 0 or not schema.data.strip():
            return True
        if schema.encoding != "jsonschema":
            return False
        try:
            doc = json.loads(schema.data)
        except (ValueError, UnicodeDecodeError):
            return False
        props = doc.get("properties") if isinstance(doc, dict) else None
        return isinstance(props, dict) and {"latitude", "longitude"} <= props.keys()
    if channel.message_encoding == "protobuf" and schema is not None:
        return _proto_has_lat_lon(schema)
    return False


def _proto_has_lat_lon(schema: SchemaInfo) -> bool:
    from weed_core.runlog.decode import protobuf_class

    try:
        names: set[str] = set(protobuf_class(schema).DESCRIPTOR.fields_by_name)
    except ValueError:
        return False
    return {"latitude", "longitude"} <= names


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
