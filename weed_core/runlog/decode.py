"""Turn raw message bytes into plain dicts: JSON (ours, schemaless) and protobuf (foxglove-sdk).

Our logs are protobuf by default, and a robot's own log may be written by ``foxglove-sdk``, whose
well-known types are protobuf too; both are decoded by :mod:`weed_core.runlog.proto_wire` from
the schema's FileDescriptorSet into the same dict shape as our JSON (field names as keys), so
the reader has one code path per schema.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from typing import Any

from weed_core.runlog.errors import RunLogError
from weed_core.runlog.mcap_records import ChannelInfo, SchemaInfo
from weed_core.runlog.proto_wire import ProtoDecoder, WireError

Decoder = Callable[[bytes], dict[str, Any]]


_JSON = json.JSONDecoder().decode  # on str: skips json.loads' encoding detection


def _json_decoder(path: str, channel: ChannelInfo) -> Decoder:
    def decode(data: bytes) -> dict[str, Any]:
        try:
            value = _JSON(data.decode("utf-8"))
        except (ValueError, UnicodeDecodeError) as exc:
            raise RunLogError(path, f"a message on {channel.topic} is not JSON: {exc}") from exc
        if not isinstance(value, dict):
            raise RunLogError(path, f"a message on {channel.topic} is not a JSON object")
        return value

    return decode


def _protobuf_decoder(path: str, channel: ChannelInfo, schema: SchemaInfo) -> Decoder:
    try:
        proto = ProtoDecoder(schema.data)
    except WireError as exc:
        raise RunLogError(
            path, f"the protobuf schema of {channel.topic} is unusable: {exc}"
        ) from exc
    if schema.name not in proto.tables:
        raise RunLogError(path, f"the schema of {channel.topic} does not define {schema.name}")
    name = schema.name

    def decode(data: bytes) -> dict[str, Any]:
        try:
            return proto.decode(data, name)
        except WireError as exc:
            raise RunLogError(path, f"a message on {channel.topic} does not decode: {exc}") from exc

    return decode


def decoder_for(path: str, channel: ChannelInfo, schema: SchemaInfo | None) -> Decoder | None:
    """Return a bytes -> dict decoder for the channel, or None for encodings we do not read."""
    if channel.message_encoding == "json":
        return _json_decoder(path, channel)
    if channel.message_encoding == "protobuf" and schema is not None:
        return _protobuf_decoder(path, channel, schema)
    return None


def num(value: Any) -> float:
    """Return a float from a JSON number, or NaN for null/missing/non-numbers."""
    if value is None or isinstance(value, bool):
        return math.nan
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def nums(values: Any, n: int) -> list[float]:
    """Return exactly ``n`` floats from a JSON list (NaN-padded, extras dropped)."""
    if type(values) is list and len(values) == n and all(type(v) is float for v in values):
        return values  # the common case, quickly
    if not isinstance(values, list):
        return [math.nan] * n
    out = [num(v) for v in values[:n]]
    return out + [math.nan] * (n - len(out))


def yaw_of(pose: Any) -> tuple[float, float, float]:
    """Return (x, y, yaw) of a foxglove Pose dict; yaw CCW about +z, wrapped to (-pi, pi]."""
    if not isinstance(pose, dict):
        return math.nan, math.nan, math.nan
    p = pose.get("position") or {}
    q = pose.get("orientation") or {}
    qx, qy, qz, qw = (num(q.get(k, 0.0)) for k in ("x", "y", "z", "w"))
    yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
    return num(p.get("x")), num(p.get("y")), yaw
