"""A chunked MCAP writer with a cheap per-message path, for logging at 1000x real time.

The `mcap` library's ``Writer.add_message`` costs about 4 us a call on our machines, mostly in
building a record object per message; at ~90 messages per simulated second that alone would take a
third of the simulator's budget at 1000x. Here a message is two ``bytearray`` appends and three
appends to a flat index list; the rare records (header, schemas, channels, metadata, attachments,
indexes, summary) are built with the `mcap` library's record classes so the format stays the
library's.

Crash safety: schemas and channels are written outside chunks at the start, and each chunk is
written and flushed to the operating system as soon as it is full, so a process that dies leaves a
file whose complete chunks a linear reader recovers (losing at most the open chunk).
"""

from __future__ import annotations

import queue
import struct
import threading
import zlib
from typing import IO, Final

import lz4.frame
import zstandard
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Attachment,
    AttachmentIndex,
    Channel,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)

MAGIC: Final = b"\x89MCAP0\r\n"
COMPRESSIONS: Final = ("zstd", "lz4", "")

# opcode, record length, channel id, sequence, log time, publish time
MESSAGE_HEADER: Final = struct.Struct("<BQHIQQ")  # 31 bytes; batch.py packs it into rows
_MESSAGE_HEADER: Final = MESSAGE_HEADER.pack
_Index = list[tuple[int, list[int]]]  # a chunk's (channel id, its time-offset pairs)
_CHUNK_HEADER: Final = struct.Struct("<BQQQQI").pack
_MESSAGE_INDEX_HEADER: Final = struct.Struct("<BQHI").pack


class ChunkedWriter:
    """Write an MCAP file record by record; messages go into compressed chunks.

    Parameters
    ----------
    stream : binary file object
        Written sequentially; ``flush`` is called after each chunk (crash safety).
    chunk_size : int
        Uncompressed bytes of messages after which a chunk is closed.
    compression : {"zstd", "lz4", ""}
    zstd_level : int
        zstd level; 3 is the library default, 1 is faster for a few per cent more bytes.
    background : bool
        Compress and write full chunks in a worker thread. zstd releases the GIL, so on a
        machine with a second core the caller (the simulator) does not wait for compression;
        the bytes written are the same either way.
    """

    def __init__(
        self,
        stream: IO[bytes],
        chunk_size: int = 64 * 1024,
        compression: str = "zstd",
        zstd_level: int = 3,
        background: bool = True,
    ) -> None:
        if compression not in COMPRESSIONS:
            raise ValueError(f"compression must be one of {COMPRESSIONS}, not {compression!r}")
        if chunk_size < 1024:
            raise ValueError(f"chunk_size must be at least 1024 bytes, not {chunk_size}")
        self._stream = stream
        self.chunk_size = chunk_size
        self.compression = compression
        self._zstd = zstandard.ZstdCompressor(level=zstd_level) if compression == "zstd" else None
        self._pos = 0
        # the open chunk: its message records, joined when it closes (one copy, where appending
        # to a bytearray copied it again as it grew)
        self._parts: list[bytes] = []
        self._len = 0
        # the open chunk's message indexes: (time, offset) pairs, by channel id
        self._pairs: list[list[int]] = [[]]
        self._schemas: list[Schema] = []
        self._channels: list[Channel] = []
        self._chunk_indexes: list[ChunkIndex] = []
        self._attachment_indexes: list[AttachmentIndex] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self._counts: dict[int, int] = {}
        self._message_count = 0
        self._start_ns = -1
        self._end_ns = 0
        self.finished = False
        self.chunks_closed = 0  # lets the recorder repeat slow-changing state in each chunk
        self._background = background
        self._queue: queue.Queue[tuple[bytes, _Index] | None] = queue.Queue(maxsize=8)
        self._worker: threading.Thread | None = None
        self._error: BaseException | None = None

    # --- records outside chunks ----------------------------------------------------------------

    def _write(self, data: bytes | bytearray) -> None:
        self._stream.write(data)
        self._pos += len(data)

    def _write_record(self, record: object) -> int:
        """Write one library record outside chunks; return its offset."""
        builder = RecordBuilder()
        record.write(builder)  # type: ignore[attr-defined]
        offset = self._pos
        self._write(builder.end())  # type: ignore[no-untyped-call]
        return offset

    def start(self, profile: str, library: str) -> None:
        """Write the magic and the header."""
        self._write(MAGIC)
        self._write_record(Header(profile=profile, library=library))

    def add_schema(self, name: str, encoding: str, data: bytes) -> int:
        """Write a schema record now (outside chunks) and return its id (from 1)."""
        self._sync()
        ident = len(self._schemas) + 1
        schema = Schema(id=ident, name=name, encoding=encoding, data=data)
        self._schemas.append(schema)
        self._write_record(schema)
        return ident

    def add_channel(
        self, topic: str, message_encoding: str, schema_id: int, metadata: dict[str, str]
    ) -> int:
        """Write a channel record now (outside chunks) and return its id (from 1)."""
        self._sync()
        ident = len(self._channels) + 1
        channel = Channel(
            id=ident,
            topic=topic,
            message_encoding=message_encoding,
            schema_id=schema_id,
            metadata=metadata,
        )
        self._channels.append(channel)
        self._counts[ident] = 0
        self._pairs.append([])
        self._write_record(channel)
        return ident

    def add_metadata(self, name: str, values: dict[str, str]) -> None:
        """Close the open chunk and write a metadata record (indexed in the summary)."""
        self._sync()
        builder = RecordBuilder()
        Metadata(name=name, metadata=values).write(builder)
        data = builder.end()  # type: ignore[no-untyped-call]
        offset = self._pos
        self._write(data)
        self._metadata_indexes.append(MetadataIndex(offset=offset, length=len(data), name=name))
        self._stream.flush()

    def add_attachment(self, name: str, media_type: str, data: bytes, log_time_ns: int) -> None:
        """Close the open chunk and write an attachment (indexed in the summary)."""
        self._sync()
        builder = RecordBuilder()
        Attachment(
            log_time=log_time_ns,
            create_time=log_time_ns,
            name=name,
            media_type=media_type,
            data=data,
        ).write(builder)
        record = builder.end()  # type: ignore[no-untyped-call]
        offset = self._pos
        self._write(record)
        self._attachment_indexes.append(
            AttachmentIndex(
                offset=offset,
                length=len(record),
                log_time=log_time_ns,
                create_time=log_time_ns,
                data_size=len(data),
                name=name,
                media_type=media_type,
            )
        )
        self._stream.flush()

    # --- messages --------------------------------------------------------------------------------

    def message(self, channel_id: int, log_time_ns: int, data: bytes) -> None:
        """Append one message to the open chunk (log time = publish time, integer ns)."""
        head = _MESSAGE_HEADER(5, 22 + len(data), channel_id, 0, log_time_ns, log_time_ns)
        self.record(channel_id, log_time_ns, head + data)

    def record(self, channel_id: int, log_time_ns: int, record: bytes) -> None:
        """Append one message record framed already (header included,
        :mod:`weed_core.runlog.batch`)."""
        pos = self._len
        pairs = self._pairs[channel_id]
        pairs.append(log_time_ns)
        pairs.append(pos)
        self._parts.append(record)
        self._len = pos + len(record)
        if self._len >= self.chunk_size:
            self._close_chunk()

    def _close_chunk(self) -> None:
        """Hand the open chunk to the worker (or write it now) and start a new one."""
        if self._error is not None:
            raise self._error
        if not self._parts:
            return
        raw = b"".join(self._parts)
        index = [(c, pairs) for c, pairs in enumerate(self._pairs) if pairs]
        self._parts = []
        self._len = 0
        self._pairs = [[] for _ in self._pairs]
        self.chunks_closed += 1
        if not self._background:
            self._write_chunk(raw, index)
            return
        if self._worker is None:
            self._worker = threading.Thread(target=self._work, name="mcap-chunks", daemon=True)
            self._worker.start()
        self._queue.put((raw, index))

    def _work(self) -> None:
        while True:
            item = self._queue.get()
            try:
                if item is None:
                    return
                if self._error is None:
                    self._write_chunk(*item)
            except BaseException as exc:  # handed to the caller at its next call
                self._error = exc
            finally:
                self._queue.task_done()

    def _sync(self) -> None:
        """Close the open chunk and wait until every chunk is on disk (before other records)."""
        self._close_chunk()
        if self._worker is not None:
            self._queue.join()
        if self._error is not None:
            raise self._error

    def _stop_worker(self) -> None:
        if self._worker is not None:
            self._queue.put(None)
            self._worker.join()
            self._worker = None

    def _write_chunk(self, raw: bytes, index: _Index) -> None:
        """Compress and write one chunk and its message indexes, and flush.

        ``index``: (channel id, [time, offset, time, offset...]) for each channel in the chunk.
        """
        if self._zstd is not None:
            packed = self._zstd.compress(raw)
        elif self.compression == "lz4":
            packed = lz4.frame.compress(raw)
        else:
            packed = raw
        start_ns = min(min(pairs[0::2]) for _, pairs in index)
        end_ns = max(max(pairs[0::2]) for _, pairs in index)
        comp = self.compression.encode()
        body_len = 8 + 8 + 8 + 4 + 4 + len(comp) + 8 + len(packed)
        chunk_offset = self._pos
        head = _CHUNK_HEADER(Opcode.CHUNK, body_len, start_ns, end_ns, len(raw), zlib.crc32(raw))
        self._write(
            head + struct.pack("<I", len(comp)) + comp + struct.pack("<Q", len(packed)) + packed
        )
        chunk_length = self._pos - chunk_offset
        index_offsets: dict[int, int] = {}
        index_start = self._pos
        parts: list[bytes] = []
        pos = index_start
        count = 0
        for channel_id, pairs in index:
            count += len(pairs) // 2
            self._counts[channel_id] += len(pairs) // 2
            payload = struct.pack(f"<{len(pairs)}Q", *pairs)
            part = _MESSAGE_INDEX_HEADER(
                Opcode.MESSAGE_INDEX, 2 + 4 + len(payload), channel_id, len(payload)
            )
            index_offsets[channel_id] = pos
            parts.append(part)
            parts.append(payload)
            pos += len(part) + len(payload)
        self._write(b"".join(parts))
        self._message_count += count
        if self._start_ns < 0 or start_ns < self._start_ns:
            self._start_ns = start_ns
        self._end_ns = max(self._end_ns, end_ns)
        self._chunk_indexes.append(
            ChunkIndex(
                message_start_time=start_ns,
                message_end_time=end_ns,
                chunk_start_offset=chunk_offset,
                chunk_length=chunk_length,
                message_index_offsets=index_offsets,
                message_index_length=self._pos - index_start,
                compression=self.compression,
                compressed_size=len(packed),
                uncompressed_size=len(raw),
            )
        )
        self._stream.flush()

    # --- end ----------------------------------------------------------------------------------

    def finish(self) -> None:
        """Close the open chunk and write the data end, summary, summary offsets and footer."""
        if self.finished:
            return
        try:
            self._sync()
        finally:
            self._stop_worker()
        self._write_record(DataEnd(data_section_crc=0))
        summary_start = self._pos
        builder = RecordBuilder()
        offsets: list[SummaryOffset] = []

        def group(opcode: int, records: list[object]) -> None:
            if not records:
                return
            start = builder.count
            for record in records:
                record.write(builder)  # type: ignore[attr-defined]
            offsets.append(
                SummaryOffset(
                    group_opcode=opcode,
                    group_start=summary_start + start,
                    group_length=builder.count - start,
                )
            )

        group(Opcode.SCHEMA, list(self._schemas))
        group(Opcode.CHANNEL, list(self._channels))
        stats = Statistics(
            message_count=self._message_count,
            schema_count=len(self._schemas),
            channel_count=len(self._channels),
            attachment_count=len(self._attachment_indexes),
            metadata_count=len(self._metadata_indexes),
            chunk_count=len(self._chunk_indexes),
            message_start_time=max(self._start_ns, 0),
            message_end_time=self._end_ns,
            channel_message_counts=dict(self._counts),
        )
        group(Opcode.STATISTICS, [stats])
        group(Opcode.CHUNK_INDEX, list(self._chunk_indexes))
        group(Opcode.ATTACHMENT_INDEX, list(self._attachment_indexes))
        group(Opcode.METADATA_INDEX, list(self._metadata_indexes))
        offset_start = summary_start + builder.count
        for offset in offsets:
            offset.write(builder)
        summary = builder.end()  # type: ignore[no-untyped-call]
        footer_head = struct.pack("<BQQQ", Opcode.FOOTER, 20, summary_start, offset_start)
        crc = zlib.crc32(footer_head, zlib.crc32(summary))
        self._write(summary)
        self._write_record(
            Footer(summary_start=summary_start, summary_offset_start=offset_start, summary_crc=crc)
        )
        self._write(MAGIC)
        self._stream.flush()
        self.finished = True
