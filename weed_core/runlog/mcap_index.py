"""The records of an MCAP file outside its messages: header, summary, index, attachments.

:class:`McapIndex` is the half of :class:`~weed_core.runlog.mcap_read.McapFile` that finds out
what a file holds: the footer and summary section (schemas, channels, chunk index, statistics,
attachment and metadata records), or, for a file without one (a crash, a stream), a linear
scan of the records. Every length is checked against the file and a limit before it is read.
"""

from __future__ import annotations

from typing import IO

from weed_core.runlog.errors import CorruptLogError, LogTooLargeError
from weed_core.runlog.mcap_records import (
    IMAGE_PREFIX,
    MAGIC,
    OP_ATTACHMENT,
    OP_ATTACHMENT_INDEX,
    OP_CHANNEL,
    OP_CHUNK,
    OP_CHUNK_INDEX,
    OP_FOOTER,
    OP_HEADER,
    OP_LEN,
    OP_MESSAGE,
    OP_METADATA,
    OP_METADATA_INDEX,
    OP_SCHEMA,
    OP_STATISTICS,
    U64,
    ChannelInfo,
    ChunkInfo,
    Contents,
    Cursor,
    SchemaInfo,
)

MAX_RECORD_BYTES = 256 * 1024**2  # anything outside chunks: attachments, summary, metadata


class McapIndex:
    """Read what an open MCAP file holds into ``contents`` (a base of ``McapFile``)."""

    path: str
    size: int
    max_chunk_bytes: int
    contents: Contents
    _f: IO[bytes]

    # --- low level ------------------------------------------------------------------------------

    def _read_at(self, offset: int, n: int) -> bytes:
        self._f.seek(offset)
        data = self._f.read(n)
        if len(data) != n:
            raise CorruptLogError(self.path, offset, f"{n} bytes wanted, {len(data)} left")
        return data

    def _record_header(self, offset: int, limit: int) -> tuple[int, int]:
        """Return (opcode, body length) of the record at ``offset``, checked against the file."""
        op, length = OP_LEN(self._read_at(offset, 9))
        if offset + 9 + length > self.size:
            raise CorruptLogError(
                self.path, offset, f"record length {length} runs past the end of the file"
            )
        if length > limit:
            raise LogTooLargeError(self.path, f"the record at byte {offset}", length, limit)
        return int(op), int(length)

    # --- summary ----------------------------------------------------------------------------------

    def _read_summary(self) -> bool:
        """Read the footer and summary section; False when the file has none (crash, stream)."""
        c = self.contents
        if self.size < 8 + 9 + 9 + 20 + 8:
            return False
        tail = self._read_at(self.size - 8 - 29, 29 + 8)
        if tail[-8:] != MAGIC or tail[0] != OP_FOOTER:
            return False
        summary_start, _offset_start = U64(tail, 9)[0], U64(tail, 17)[0]
        footer_at = self.size - 8 - 29
        if summary_start == 0 or not 8 <= summary_start <= footer_at:
            return False
        if footer_at - summary_start > MAX_RECORD_BYTES:
            raise LogTooLargeError(
                self.path, "the summary section", footer_at - summary_start, MAX_RECORD_BYTES
            )
        self._read_header()
        data = self._read_at(summary_start, footer_at - summary_start)
        pos = 0
        meta_offsets: list[int] = []
        attach_offsets: list[int] = []
        counted: tuple[int, int] | None = None  # the statistics' attachment and metadata counts
        while pos + 9 <= len(data):
            op, length = OP_LEN(data, pos)
            at = summary_start + pos
            if pos + 9 + length > len(data):
                raise CorruptLogError(self.path, at, "summary record runs past the footer")
            cur = Cursor(self.path, memoryview(data)[pos + 9 : pos + 9 + length], at)
            if op == OP_SCHEMA:
                s = self._schema(cur)
                c.schemas[s.id] = s
            elif op == OP_CHANNEL:
                ch = self._channel(cur)
                c.channels[ch.id] = ch
            elif op == OP_CHUNK_INDEX:
                c.chunks.append(self._chunk_index(cur))
            elif op == OP_STATISTICS:
                cur.u64()
                cur.u16()
                cur.u32()  # channels
                counted = (cur.u32(), cur.u32())  # attachments, metadata records
                cur.u32()  # chunks
                c.start_ns, c.end_ns = cur.u64(), cur.u64()
                c.message_counts = cur.u16_u64_map()
            elif op == OP_METADATA_INDEX:
                meta_offsets.append(cur.u64())
            elif op == OP_ATTACHMENT_INDEX:
                at_offset = cur.u64()
                cur.u64(), cur.u64(), cur.u64(), cur.u64()  # length, times, data size
                name = cur.string()
                if name.startswith(IMAGE_PREFIX):
                    c.images[name] = at_offset
                else:
                    attach_offsets.append(at_offset)
            pos += 9 + length
        has_messages = c.message_counts is None or sum(c.message_counts.values()) > 0
        if (has_messages and not c.chunks) or (c.chunks and not c.channels):
            return False  # unchunked messages or channels only inside chunks: scan instead
        for off in meta_offsets:
            self._top_record(off)
        for off in attach_offsets:
            self._top_record(off)
        indexed = (len(attach_offsets) + len(c.images), len(meta_offsets))
        if counted is None:
            unlisted = indexed == (0, 0)
        else:
            unlisted = counted[0] > indexed[0] or counted[1] > indexed[1]
        if unlisted:
            # the summary's indexes are optional: the statistics count records they do not
            # list (or there are neither), so the data section is walked for them
            self._top_records(summary_start, set(meta_offsets) | set(attach_offsets))
        c.chunks.sort(key=lambda k: k.offset)
        c.indexed = True
        return True

    def _read_header(self) -> None:
        op, length = self._record_header(8, MAX_RECORD_BYTES)
        if op != OP_HEADER:
            raise CorruptLogError(self.path, 8, f"first record has opcode {op}, not a header")
        cur = Cursor(self.path, self._read_at(17, length), 8)
        self.contents.header_profile = cur.string()
        self.contents.header_library = cur.string()

    def _top_record(self, offset: int) -> None:
        """Read one metadata or attachment record outside chunks into the contents."""
        op, length = self._record_header(offset, MAX_RECORD_BYTES)
        cur = Cursor(self.path, self._read_at(offset + 9, length), offset)
        if op == OP_METADATA:
            name = cur.string()
            self.contents.metadata[name] = cur.str_map()
        elif op == OP_ATTACHMENT:
            cur.u64(), cur.u64()
            name, media_type = cur.string(), cur.string()
            if name.startswith(IMAGE_PREFIX):
                self.contents.images[name] = offset
            else:
                self.contents.attachments[name] = (media_type, cur.raw(cur.u64()))

    def _top_records(self, end: int, known: set[int]) -> None:
        """Read the attachments and metadata between the header and ``end`` not yet read.

        One 9-byte read per record: chunks and the rest are skipped by their length.
        """
        pos = 8
        while pos + 9 <= end:
            op, length = OP_LEN(self._read_at(pos, 9))
            if pos + 9 + length > end:
                raise CorruptLogError(self.path, pos, "a record runs into the summary section")
            if op in (OP_ATTACHMENT, OP_METADATA) and pos not in known:
                self._top_record(pos)
            elif op == OP_FOOTER:
                return
            pos += 9 + length

    def attachment_at(self, offset: int) -> tuple[str, str, bytes]:
        """Return (name, media type, data) of the attachment record at ``offset``."""
        op, length = self._record_header(offset, MAX_RECORD_BYTES)
        if op != OP_ATTACHMENT:
            raise CorruptLogError(self.path, offset, f"opcode {op} where an attachment should be")
        cur = Cursor(self.path, self._read_at(offset + 9, length), offset)
        cur.u64(), cur.u64()
        name, media_type = cur.string(), cur.string()
        return name, media_type, cur.raw(cur.u64())

    def _schema(self, cur: Cursor) -> SchemaInfo:
        sid = cur.u16()
        name, encoding = cur.string(), cur.string()
        return SchemaInfo(sid, name, encoding, cur.raw(cur.u32()))

    def _channel(self, cur: Cursor) -> ChannelInfo:
        cid, sid = cur.u16(), cur.u16()
        topic, encoding = cur.string(), cur.string()
        return ChannelInfo(cid, sid, topic, encoding, cur.str_map())

    def _chunk_index(self, cur: Cursor) -> ChunkInfo:
        start, end, offset, length = cur.u64(), cur.u64(), cur.u64(), cur.u64()
        channels = frozenset(cur.u16_u64_map())
        cur.u64()
        compression = cur.string()
        cur.u64()
        usize = cur.u64()
        if offset + length > self.size:
            raise CorruptLogError(self.path, cur.offset, "a chunk index points past the file")
        if usize > self.max_chunk_bytes:
            raise LogTooLargeError(
                self.path, f"the chunk at byte {offset}", usize, self.max_chunk_bytes
            )
        return ChunkInfo(offset, length, start, end, compression, usize, channels)

    # --- linear scan ------------------------------------------------------------------------------

    def _scan(self) -> None:
        """Walk the records from the start; stop quietly where a crash cut the file."""
        c = self.contents
        self._read_header()
        pos = 8
        while pos + 9 <= self.size:
            op, length = OP_LEN(self._read_at(pos, 9))
            if pos + 9 + length > self.size:
                c.truncated = True  # the record being written when the writer died
                return
            if op == OP_CHUNK:
                if length > self.max_chunk_bytes + 1024:
                    raise LogTooLargeError(
                        self.path, f"the chunk at byte {pos}", length, self.max_chunk_bytes
                    )
                cur = Cursor(self.path, self._read_at(pos + 9, min(length, 64)), pos)
                start, end, usize, _crc = cur.u64(), cur.u64(), cur.u64(), cur.u32()
                if usize > self.max_chunk_bytes:
                    raise LogTooLargeError(
                        self.path, f"the chunk at byte {pos}", usize, self.max_chunk_bytes
                    )
                info = ChunkInfo(pos, 9 + length, start, end, cur.string(), usize, None)
                c.chunks.append(info)
                c.start_ns = start if c.start_ns is None else min(c.start_ns, start)
                c.end_ns = end if c.end_ns is None else max(c.end_ns, end)
            elif op in (OP_SCHEMA, OP_CHANNEL):
                cur = Cursor(self.path, self._read_at(pos + 9, length), pos)
                if op == OP_SCHEMA:
                    s = self._schema(cur)
                    c.schemas[s.id] = s
                else:
                    ch = self._channel(cur)
                    c.channels[ch.id] = ch
            elif op in (OP_METADATA, OP_ATTACHMENT):
                self._top_record(pos)
            elif op == OP_MESSAGE:
                c.loose_messages = True
            elif op == OP_FOOTER:
                return
            pos += 9 + length
        c.truncated = True

    def _define(self, op: int, record: memoryview, offset: int) -> int:
        """Take in a schema or channel record met inside a chunk (both walks meet them).

        Returns the channel id a channel record defines (a walk forgets what it decided about
        that id), or -1 for a schema. The first definition of an id wins, as in the summary.
        """
        if op == OP_SCHEMA:
            s = self._schema(Cursor(self.path, record, offset))
            self.contents.schemas.setdefault(s.id, s)
            return -1
        info = self._channel(Cursor(self.path, record, offset))
        self.contents.channels.setdefault(info.id, info)
        return info.id
