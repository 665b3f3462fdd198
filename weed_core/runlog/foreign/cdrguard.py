"""Check a ROS 2 message's declared lengths against its bytes and the caps before decoding it.

``mcap_ros2``'s decoder believes every sequence length it reads: a 1.9 KB MCAP whose own
schema declared a sequence of 8 million empty structs (one zero byte each, which zstd packs
into nothing) was decoded into 8 million Python objects, +913 MB after 13 s, about 117 bytes
of memory per byte of message. :class:`BoundedDecoderFactory` wraps its factory: a schema is
refused when its text or field count passes the caps (:mod:`defguard`), or when its fixed
parts alone build too many structs; a message whose schema can hold a sequence of structs is
first walked without building anything (lengths, alignment, strings, the bytes left), and
refused when a sequence claims more elements than the bytes left can hold, or when the
structs it would build pass :data:`MAX_MESSAGE_ITEMS`.

Written here rather than taken from a library: no Python CDR reader checks lengths before it
allocates. The walk follows ``mcap_ros2``'s own reading rules (alignment from byte 4, an
empty struct is one byte, bounded sequences carry a length) and uses the message definitions
that ``mcap_ros2`` parses (``_for_each_msgdef``), so it judges what the decoder would read.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from typing import Any

from weed_core.runlog.foreign import defguard

MAX_MESSAGE_ITEMS = 65_536  # structs one message may build (every sequence of structs counted)
_SIZES = {
    "bool": 1, "byte": 1, "char": 1, "int8": 1, "uint8": 1, "int16": 2, "uint16": 2,
    "int32": 4, "uint32": 4, "float32": 4, "int64": 8, "uint64": 8, "float64": 8,
}  # fmt: skip
_U32 = struct.Struct("<I")
_U32BE = struct.Struct(">I")


class MessageBoundsError(ValueError):
    """A message or schema declares more than its bytes or the caps allow."""


def _definitions(name: str, text: str) -> dict[str, Any]:
    """Return the message specifications ``mcap_ros2`` builds from a schema, by type name."""
    from mcap_ros2._dynamic import TimeDefinition, _for_each_msgdef

    defs: dict[str, Any] = {
        "builtin_interfaces/Time": TimeDefinition,
        "builtin_interfaces/Duration": TimeDefinition,
    }

    def keep(full: str, short: str, spec: Any) -> None:
        defs[full] = spec
        defs[short] = spec

    _for_each_msgdef(name, text, keep)
    return defs


class _Plan:
    """What a schema's messages can build: checked once per schema, walked per message."""

    def __init__(self, name: str, text: str) -> None:
        self.defs = _definitions(name, text)
        self.root = self.defs.get(name)
        self._dynamic: dict[str, bool] = {}
        self._static: dict[str, int] = {}
        if self.root is not None:
            items = self._static_items(name, ())
            if items > MAX_MESSAGE_ITEMS:
                raise MessageBoundsError(
                    f"schema {name} builds {items} structs per message even without "
                    f"sequences; the limit is {MAX_MESSAGE_ITEMS}"
                )
        self.walk_needed = self.root is not None and self._has_sequence_of_structs(name, ())

    def _nested(self, field: Any) -> tuple[str, Any]:
        key = f"{field.type.pkg_name}/{field.type.type}"
        return key, self.defs.get(key)

    def _static_items(self, key: str, stack: tuple[str, ...]) -> int:
        if key in self._static:
            return self._static[key]
        if key in stack:  # a struct inside itself: the decoder would recurse forever
            raise MessageBoundsError(f"type {key} contains itself")
        n = 1
        for field in self.defs[key].fields:
            if field.type.is_primitive_type():
                continue
            sub, spec = self._nested(field)
            if spec is None:
                continue  # the decoder says which definition is missing
            if field.type.is_array and not field.type.is_fixed_size_array():
                continue  # counted per message by the walk
            times = field.type.array_size if field.type.is_array else 1
            n += (times or 0) * self._static_items(sub, (*stack, key))
            if n > MAX_MESSAGE_ITEMS:
                break
        self._static[key] = n
        return n

    def _has_sequence_of_structs(self, key: str, stack: tuple[str, ...]) -> bool:
        if key in self._dynamic:
            return self._dynamic[key]
        found = False
        for field in self.defs[key].fields:
            if field.type.is_primitive_type():
                continue
            sub, spec = self._nested(field)
            if spec is None or sub in stack:
                continue
            sequence = field.type.is_array and not field.type.is_fixed_size_array()
            if sequence or self._has_sequence_of_structs(sub, (*stack, key)):
                found = True
                break
        self._dynamic[key] = found
        return found

    def check(self, data: bytes) -> None:
        """Walk one message's CDR without building it; raise when it claims too much."""
        if len(data) < 4 or self.root is None:
            return  # the decoder raises its own error
        walker = _Walker(data, self.defs)
        walker.struct(self.root)


class _Walker:
    """Follow the reads ``mcap_ros2``'s CdrReader would make, counting structs."""

    def __init__(self, data: bytes, defs: dict[str, Any]) -> None:
        self.data, self.defs, self.off, self.items = data, defs, 4, 0
        self.u32 = _U32 if data[1] & 1 else _U32BE

    def _align(self, size: int) -> None:
        rem = (self.off - 4) % size
        if rem:
            self.off += size - rem

    def _length(self) -> int:
        self._align(4)
        if self.off + 4 > len(self.data):
            raise MessageBoundsError(f"a length at byte {self.off} runs past the message")
        (n,) = self.u32.unpack_from(self.data, self.off)
        self.off += 4
        return int(n)

    def _skip(self, size: int, count: int = 1) -> None:
        if size > 1:
            self._align(size)
        self.off += size * count
        if self.off > len(self.data):
            raise MessageBoundsError(
                f"{count} values of {size} bytes run past the message ({len(self.data)} bytes)"
            )

    def _strings(self, count: int) -> None:
        for _ in range(count):
            self._skip(1, self._length())

    def struct(self, spec: Any) -> None:
        self.items += 1
        if not spec.fields:
            self._skip(1)  # ROS 2's structure_needs_at_least_one_member byte
        for field in spec.fields:
            t = field.type
            fixed = t.is_array and t.is_fixed_size_array() and t.array_size is not None
            count = 1 if not t.is_array else (t.array_size if fixed else self._length())
            if t.is_primitive_type():
                if t.type in ("string", "wstring"):
                    self._strings(count)
                else:
                    self._skip(_SIZES.get(t.type, 1), count)
                continue
            sub = self.defs.get(f"{t.pkg_name}/{t.type}")
            if sub is None:
                return  # the decoder names the missing definition
            if t.is_array:
                left = len(self.data) - self.off
                if not fixed and count > left:  # every struct takes at least a byte here
                    raise MessageBoundsError(
                        f"field {field.name!r} declares {count} items of {t.type} with "
                        f"{left} bytes left in the message"
                    )
                if self.items + count > MAX_MESSAGE_ITEMS:
                    raise MessageBoundsError(
                        f"field {field.name!r} declares {count} items of {t.type}; a message "
                        f"may hold {MAX_MESSAGE_ITEMS} structs in all"
                    )
            for _ in range(count):
                self.struct(sub)


class BoundedDecoderFactory:
    """``mcap_ros2``'s DecoderFactory with the schema and message checks of this module."""

    def __init__(self) -> None:
        from mcap_ros2.decoder import DecoderFactory

        self._inner = DecoderFactory()

    def decoder_for(self, message_encoding: str, schema: Any) -> Callable[[bytes], Any] | None:
        """Return a decoder that checks each message first; raise for a schema over the caps."""
        if schema is None or schema.encoding != "ros2msg" or message_encoding != "cdr":
            return self._inner.decoder_for(message_encoding, schema)  # type: ignore[no-any-return]
        if len(schema.data) > defguard.MAX_DEFINITION_BYTES:
            raise MessageBoundsError(
                f"the schema is {len(schema.data)} bytes; the limit is "
                f"{defguard.MAX_DEFINITION_BYTES}"
            )
        text = schema.data.decode("utf-8", "replace")
        fields = defguard.count_fields(text)
        if fields > defguard.MAX_DEFINITION_FIELDS:
            raise MessageBoundsError(
                f"the schema has {fields} fields; the limit is {defguard.MAX_DEFINITION_FIELDS}"
            )
        plan = _Plan(schema.name, text)
        dec = self._inner.decoder_for(message_encoding, schema)
        if dec is None or not plan.walk_needed:
            return dec  # type: ignore[no-any-return]

        def bounded(data: bytes) -> Any:
            plan.check(data)
            return dec(data)

        return bounded
