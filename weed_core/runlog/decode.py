"""Turn raw message bytes into plain dicts: JSON (ours, schemaless) and protobuf (foreign logs).

We write JSON only, but a robot's own log may be written by ``foxglove-sdk`` or another tool
whose well-known types are protobuf. Those are parsed by ``mcap-protobuf-support`` (the message
classes built from the schema's FileDescriptorSet, parsed by protobuf's C core) and turned into
the same dict shape as our JSON (field names as keys), so the reader has one code path per
schema.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from typing import Any

from mcap.records import Schema
from mcap_protobuf.decoder import DecoderFactory

from weed_core.runlog.errors import RunLogError
from weed_core.runlog.mcap_records import ChannelInfo, SchemaInfo

Decoder = Callable[[bytes], dict[str, Any]]
BatchDecoder = Callable[[list[bytes]], list[dict[str, Any]]]


_JSON = json.JSONDecoder().decode  # on str: skips json.loads' encoding detection
_RAW = json.JSONDecoder().raw_decode  # (value, end); decode() adds whitespace and end checks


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


def protobuf_class(schema: SchemaInfo) -> Any:
    """Return the protobuf message class a schema record defines; ValueError if it has none."""
    record = Schema(id=schema.id, name=schema.name, encoding=schema.encoding, data=schema.data)
    try:
        # the factory's decoder parses into a fresh instance of the generated class
        decode = DecoderFactory().decoder_for("protobuf", record)
        if decode is None:
            raise ValueError(f"schema encoding {schema.encoding!r} is not protobuf")
        return type(decode(b""))
    except Exception as exc:  # DecodeError, McapError, TypeError of a bad descriptor
        raise ValueError(str(exc) or type(exc).__name__) from exc


def message_dict(msg: Any) -> dict[str, Any]:
    """Return a protobuf message as a dict of field names, like our JSON.

    Enums stay numbers and 64-bit integers ints; scalars without presence take their proto3
    default when absent; fields with presence (sub-messages, ``optional``) are left out.
    """
    out: dict[str, Any] = {}
    for field in msg.DESCRIPTOR.fields:
        name = field.name
        if field.has_presence and not msg.HasField(name):
            continue
        value = getattr(msg, name)
        sub = field.message_type
        if sub is not None and sub.GetOptions().map_entry:
            inner = sub.fields_by_name["value"].message_type is not None
            out[name] = {k: message_dict(v) if inner else v for k, v in value.items()}
        elif field.is_repeated:
            out[name] = [message_dict(v) for v in value] if sub is not None else list(value)
        else:
            out[name] = message_dict(value) if sub is not None else value
    return out


def _protobuf_decoder(path: str, channel: ChannelInfo, schema: SchemaInfo) -> Decoder:
    try:
        cls = protobuf_class(schema)
    except ValueError as exc:
        raise RunLogError(
            path, f"the protobuf schema of {channel.topic} is unusable: {exc}"
        ) from exc

    def decode(data: bytes) -> dict[str, Any]:
        msg = cls()
        try:
            msg.ParseFromString(data)
        except Exception as exc:  # protobuf's DecodeError
            raise RunLogError(path, f"a message on {channel.topic} does not decode: {exc}") from exc
        return message_dict(msg)

    return decode


def _json_batch_decoder(one: Decoder) -> BatchDecoder:
    """Decode many JSON messages with ``raw_decode`` mapped over them, checked as a batch.

    The same values as ``one`` on each message: a batch whose messages are all an object with
    nothing around it takes the fast way; any other (whitespace, not an object, not JSON) is
    decoded message by message by ``one``, which also raises its error.
    """

    def decode(payloads: list[bytes]) -> list[dict[str, Any]]:
        try:
            texts = list(map(bytes.decode, payloads))
            values, ends = zip(*map(_RAW, texts), strict=True)
        except (ValueError, RecursionError):  # not UTF-8, not JSON, too deep
            return list(map(one, payloads))
        if list(ends) != list(map(len, texts)) or set(map(type, values)) != {dict}:
            return list(map(one, payloads))
        return list(values)

    return decode


def batch_decoder_for(
    path: str, channel: ChannelInfo, schema: SchemaInfo | None
) -> BatchDecoder | None:
    """Return a decoder of a list of messages of the channel (as ``decoder_for``, message-wise)."""
    one = decoder_for(path, channel, schema)
    if one is None:
        return None
    if channel.message_encoding == "json":
        return _json_batch_decoder(one)
    return lambda payloads: list(map(one, payloads))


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
    except OverflowError:  # an integer beyond float range (JSON integers have no limit)
        return math.inf if value > 0 else -math.inf


def nums(values: Any, n: int) -> list[float]:
    """Return exactly ``n`` floats from a JSON list (NaN-padded, extras dropped)."""
    if type(values) is list and len(values) == n and all(type(v) is float for v in values):
        return values  # the common case, quickly
    if not isinstance(values, list):
        return [math.nan] * n
    out = [num(v) for v in values[:n]]
    return out + [math.nan] * (n - len(out))
