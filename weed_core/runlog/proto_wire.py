"""Protobuf wire format by hand: varints for the writer, a descriptor-driven decoder for the reader.

The decoder reads any protobuf message given the FileDescriptorSet the MCAP schema record
carries (so it follows whatever field numbers the writer used) and returns plain dicts with the
field names, like ``MessageToDict`` but several times faster, because it walks the bytes with
``struct.unpack_from`` instead of building message objects. Enums come back as numbers, 64-bit
integers as ints, missing scalar fields as their proto3 defaults (fields with presence, such as
LocationFix's ``heading``, stay absent).
"""

from __future__ import annotations

import struct
from typing import Any

from google.protobuf import descriptor_pb2  # type: ignore[import-untyped]

_D = struct.Struct("<d").unpack_from
_FL = struct.Struct("<f").unpack_from
_I32 = struct.Struct("<i").unpack_from
_U32 = struct.Struct("<I").unpack_from
_I64 = struct.Struct("<q").unpack_from
_U64 = struct.Struct("<Q").unpack_from

F = descriptor_pb2.FieldDescriptorProto
_DEFAULTS: dict[int, Any] = {
    F.TYPE_DOUBLE: 0.0,
    F.TYPE_FLOAT: 0.0,
    F.TYPE_STRING: "",
    F.TYPE_BYTES: b"",
    F.TYPE_BOOL: False,
}


def varint(n: int) -> bytes:
    """Encode a non-negative int as a protobuf varint."""
    if n < 0x80:
        return bytes((n,))
    out = bytearray()
    while n >= 0x80:
        out.append((n & 0x7F) | 0x80)
        n >>= 7
    out.append(n)
    return bytes(out)


def length_delimited(field: int, data: bytes) -> bytes:
    """Encode a length-delimited field (string, bytes, sub-message)."""
    return varint(field << 3 | 2) + varint(len(data)) + data


def timestamp(t_ns: int) -> bytes:
    """Encode a google.protobuf.Timestamp (both fields written, even when zero)."""
    sec, nsec = divmod(t_ns, 1_000_000_000)
    return b"\x08" + varint(sec) + b"\x10" + varint(nsec)


class WireError(ValueError):
    """The bytes are not a valid encoding of the message."""


# per message: field number -> (name, type, sub-message full name, repeated)
Table = dict[int, tuple[str, int, str, bool]]


class ProtoDecoder:
    """Decode messages of one FileDescriptorSet into dicts."""

    def __init__(self, file_descriptor_set: bytes) -> None:
        try:
            fds = descriptor_pb2.FileDescriptorSet.FromString(file_descriptor_set)
        except Exception as exc:  # protobuf's DecodeError
            raise WireError(f"not a FileDescriptorSet: {exc}") from exc
        self.tables: dict[str, Table] = {}
        self.defaults: dict[str, dict[str, Any]] = {}
        for fd in fds.file:
            prefix = f"{fd.package}." if fd.package else ""
            for msg in fd.message_type:
                self._add(prefix, msg)

    def _add(self, prefix: str, msg: Any) -> None:
        full = prefix + msg.name
        table: Table = {}
        defaults: dict[str, Any] = {}
        for f in msg.field:
            repeated = f.label == F.LABEL_REPEATED
            table[f.number] = (f.name, f.type, f.type_name.lstrip("."), repeated)
            if repeated:
                defaults[f.name] = []
            elif not f.proto3_optional and f.type != F.TYPE_MESSAGE:
                defaults[f.name] = _DEFAULTS.get(f.type, 0)
        self.tables[full] = table
        self.defaults[full] = defaults
        for nested in msg.nested_type:
            self._add(full + ".", nested)

    def decode(self, data: bytes, message: str) -> dict[str, Any]:
        """Decode ``data`` as the message type ``message`` (full name, e.g. foxglove.Pose)."""
        table = self.tables.get(message)
        if table is None:
            raise WireError(f"no message type {message!r} in the schema")
        try:
            return self._decode(data, 0, len(data), message, table)
        except (IndexError, struct.error, UnicodeDecodeError, RecursionError) as exc:
            raise WireError(f"bad {message} encoding: {exc}") from exc

    def _decode(
        self, data: bytes, pos: int, end: int, message: str, table: Table
    ) -> dict[str, Any]:
        out: dict[str, Any] = dict(self.defaults[message])
        for name, value in out.items():
            if value == []:
                out[name] = []
        while pos < end:
            key, pos = _read_varint(data, pos)
            number, wire = key >> 3, key & 7
            if wire == 0:
                value, pos = _read_varint(data, pos)
            elif wire == 1:
                value, pos = data[pos : pos + 8], pos + 8
            elif wire == 2:
                length, pos = _read_varint(data, pos)
                value, pos = (pos, pos + length), pos + length
            elif wire == 5:
                value, pos = data[pos : pos + 4], pos + 4
            else:
                raise WireError(f"wire type {wire} in {message}")
            if pos > end:
                raise WireError(f"field {number} of {message} runs past the end")
            field = table.get(number)
            if field is None:
                continue  # unknown field: skip, as protobuf does
            name, kind, sub, repeated = field
            if wire == 2 and kind not in (F.TYPE_STRING, F.TYPE_BYTES, F.TYPE_MESSAGE):
                start, stop = value
                items = _unpack_packed(data, start, stop, kind)
                if repeated:
                    out[name].extend(items)
                elif items:
                    out[name] = items[-1]
                continue
            if wire == 2:
                start, stop = value
                if kind == F.TYPE_MESSAGE:
                    sub_table = self.tables.get(sub)
                    if sub_table is None:
                        raise WireError(f"no message type {sub!r} in the schema")
                    item: Any = self._decode(data, start, stop, sub, sub_table)
                elif kind == F.TYPE_STRING:
                    item = data[start:stop].decode("utf-8")
                else:
                    item = bytes(data[start:stop])
            else:
                item = _scalar(value, kind, wire)
            if repeated:
                out[name].append(item)
            else:
                out[name] = item
        return out


def _read_varint(data: bytes, pos: int) -> tuple[int, int]:
    b = data[pos]
    if b < 0x80:
        return b, pos + 1
    result, shift = b & 0x7F, 7
    while True:
        pos += 1
        b = data[pos]
        result |= (b & 0x7F) << shift
        if b < 0x80:
            return result, pos + 1
        shift += 7
        if shift > 63:
            raise WireError("varint longer than 10 bytes")


def _scalar(value: Any, kind: int, wire: int) -> Any:
    if wire == 1:
        if kind == F.TYPE_DOUBLE:
            return _D(value)[0]
        return (_I64 if kind in (F.TYPE_SFIXED64, F.TYPE_INT64) else _U64)(value)[0]
    if wire == 5:
        if kind == F.TYPE_FLOAT:
            return _FL(value)[0]
        return (_I32 if kind == F.TYPE_SFIXED32 else _U32)(value)[0]
    if kind in (F.TYPE_SINT32, F.TYPE_SINT64):
        return (value >> 1) ^ -(value & 1)
    if kind == F.TYPE_BOOL:
        return value != 0
    if kind in (F.TYPE_INT32, F.TYPE_INT64, F.TYPE_ENUM) and value >= 1 << 63:
        return value - (1 << 64)
    return value


def _unpack_packed(data: bytes, start: int, stop: int, kind: int) -> list[Any]:
    if kind == F.TYPE_DOUBLE:
        n = (stop - start) // 8
        return list(struct.unpack_from(f"<{n}d", data, start))
    if kind == F.TYPE_FLOAT:
        n = (stop - start) // 4
        return list(struct.unpack_from(f"<{n}f", data, start))
    if kind in (F.TYPE_FIXED64, F.TYPE_SFIXED64):
        n = (stop - start) // 8
        return list(
            struct.unpack_from(f"<{n}{'q' if kind == F.TYPE_SFIXED64 else 'Q'}", data, start)
        )
    if kind in (F.TYPE_FIXED32, F.TYPE_SFIXED32):
        n = (stop - start) // 4
        return list(
            struct.unpack_from(f"<{n}{'i' if kind == F.TYPE_SFIXED32 else 'I'}", data, start)
        )
    items = []
    pos = start
    while pos < stop:
        v, pos = _read_varint(data, pos)
        items.append(_scalar(v, kind, 0))
    return items
