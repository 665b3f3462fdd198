"""MCAP record layouts for the reader: opcodes, what a file holds, and a bounds-checked cursor.

Field orders follow the MCAP specification; every read is checked against the record's length so
a malformed record becomes a :class:`~weed_core.runlog.errors.CorruptLogError` naming its offset.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field

from weed_core.runlog.errors import CorruptLogError

MAGIC = b"\x89MCAP0\r\n"

U16 = struct.Struct("<H").unpack_from
U32 = struct.Struct("<I").unpack_from
U64 = struct.Struct("<Q").unpack_from
OP_LEN = struct.Struct("<BQ").unpack_from
MSG = struct.Struct("<HIQQ").unpack_from

OP_HEADER, OP_FOOTER, OP_SCHEMA, OP_CHANNEL, OP_MESSAGE, OP_CHUNK = 1, 2, 3, 4, 5, 6
OP_CHUNK_INDEX, OP_ATTACHMENT, OP_STATISTICS, OP_METADATA = 8, 9, 11, 12
OP_ATTACHMENT_INDEX, OP_METADATA_INDEX, OP_DATA_END = 10, 13, 15


@dataclass(frozen=True)
class SchemaInfo:
    """A schema record."""

    id: int
    name: str
    encoding: str
    data: bytes


@dataclass(frozen=True)
class ChannelInfo:
    """A channel record."""

    id: int
    schema_id: int
    topic: str
    message_encoding: str
    metadata: dict[str, str]


@dataclass(frozen=True)
class ChunkInfo:
    """Where a chunk is and what it holds; ``channels`` is None when no index says."""

    offset: int
    length: int
    start_ns: int
    end_ns: int
    compression: str
    uncompressed_size: int
    channels: frozenset[int] | None


IMAGE_PREFIX = "weed.image/"


@dataclass
class Contents:
    """What the file holds, from its summary or a linear scan."""

    header_library: str = ""
    header_profile: str = ""
    schemas: dict[int, SchemaInfo] = field(default_factory=dict)
    channels: dict[int, ChannelInfo] = field(default_factory=dict)
    chunks: list[ChunkInfo] = field(default_factory=list)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    attachments: dict[str, tuple[str, bytes]] = field(default_factory=dict)  # name: type, data
    # camera images kept as attachments (``IMAGE_PREFIX`` names): name -> record offset; their
    # data is read only when asked for (McapFile.attachment_at), not with the summary
    images: dict[str, int] = field(default_factory=dict)
    message_counts: dict[int, int] | None = None  # from statistics
    start_ns: int | None = None
    end_ns: int | None = None
    loose_messages: bool = False  # messages outside chunks (seen by the linear scan)
    indexed: bool = False  # summary with chunk index read
    truncated: bool = False  # the file ends mid-record or without a footer

    def found(self, limit: int = 20) -> str:
        """Describe the channels, ``topic (schema, message encoding, count)``, for refusals.

        The count is left out when the file has no statistics (a crashed or streamed log).
        """
        if not self.channels:
            return "the log holds no channels"
        counts = self.message_counts
        items = []
        for ch in sorted(self.channels.values(), key=lambda c: (c.topic, c.id)):
            s = self.schemas.get(ch.schema_id)
            what = (s.name or "unnamed schema") if s is not None else "no schema"
            n = f", {counts.get(ch.id, 0)}" if counts is not None else ""
            items.append(f"{ch.topic} ({what}, {ch.message_encoding}{n})")
        more = f" and {len(items) - limit} more" if len(items) > limit else ""
        return "found: " + ", ".join(items[:limit]) + more


class Cursor:
    """Read fields from a record body, naming the record's offset when it runs short."""

    def __init__(self, path: str, data: bytes | memoryview, offset: int) -> None:
        self.path, self.data, self.offset, self.pos = path, data, offset, 0

    def _need(self, n: int) -> None:
        if n < 0 or self.pos + n > len(self.data):
            raise CorruptLogError(self.path, self.offset, "a field runs past the record's end")

    def u16(self) -> int:
        self._need(2)
        (v,) = U16(self.data, self.pos)
        self.pos += 2
        return int(v)

    def u32(self) -> int:
        self._need(4)
        (v,) = U32(self.data, self.pos)
        self.pos += 4
        return int(v)

    def u64(self) -> int:
        self._need(8)
        (v,) = U64(self.data, self.pos)
        self.pos += 8
        return int(v)

    def raw(self, n: int) -> bytes:
        self._need(n)
        out = bytes(self.data[self.pos : self.pos + n])
        self.pos += n
        return out

    def string(self) -> str:
        raw = self.raw(self.u32())
        try:
            return raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise CorruptLogError(self.path, self.offset, "a string is not UTF-8") from exc

    def str_map(self) -> dict[str, str]:
        n = self.u32()
        self._need(n)
        end = self.pos + n
        out: dict[str, str] = {}
        while self.pos < end:
            key = self.string()
            out[key] = self.string()
        return out

    def u16_u64_map(self) -> dict[int, int]:
        n = self.u32()
        self._need(n)
        end = self.pos + n
        out: dict[int, int] = {}
        while self.pos < end:
            key = self.u16()
            out[key] = self.u64()
        return out
