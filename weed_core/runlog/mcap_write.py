"""A chunked MCAP writer for logs made at thousands of times real time.

The `mcap` library's ``Writer.add_message`` costs about 4 us a call on our machines, mostly in
building a record object per message; at ~70 messages per simulated second that alone would take
a good part of the simulator's budget. Here the caller hands over whole chunks: their message
records (joined once) and their message indexes, packed already
(:func:`weed_core.runlog.batch.chunks` lays them out with numpy). The rare records (header,
schemas, channels, metadata, attachments, indexes, summary) are built with the `mcap` library's
record classes so the format stays the library's.

Crash safety: schemas and channels are written outside chunks at the start, and each chunk is
written and flushed to the operating system as soon as it is handed over, so a process that dies
leaves a file whose complete chunks a linear reader recovers.
"""

from __future__ import annotations

import queue
import struct
import threading
import zlib
from collections.abc import Sequence
from typing import IO, Final

import lz4.frame
import numpy as np
import zstandard
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Attachment,
    AttachmentIndex,
    Channel,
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
# a chunk's message indexes: (channel id, its (log time, offset) pairs as little-endian u64)
_Index = list[tuple[int, bytes]]
_CHUNK_HEADER: Final = struct.Struct("<BQQQQI").pack
_MESSAGE_INDEX_HEADER: Final = struct.Struct("<BQHI").pack
_CHUNK_INDEX_HEAD: Final = struct.Struct("<BQQQQQI").pack
_INDEX_OFFSET: Final = struct.Struct("<HQ").pack
_CHUNK_INDEX_TAIL: Final = struct.Struct("<QI").pack
_SIZES: Final = struct.Struct("<QQ").pack


def zstd_compressor(level: int) -> zstandard.ZstdCompressor:
    """A zstd compressor at ``level``; at the fast levels (1 and below) with a hash table of
    2**10 entries instead of the 2**14 zstd picks for a 256 KiB chunk. Our chunks are JSON
    that repeats itself every record: on the finale's log the small table is faster (0.041 ->
    0.035 s) and the log 2.5 % smaller."""
    if level > 1:
        return zstandard.ZstdCompressor(level=level)
    params = zstandard.ZstdCompressionParameters.from_level(level, hash_log=10)
    return zstandard.ZstdCompressor(compression_params=params)


def chunk_index(
    start_ns: int,
    end_ns: int,
    offset: int,
    length: int,
    index_offsets: dict[int, int],
    index_length: int,
    compression: bytes,
    compressed_size: int,
    uncompressed_size: int,
) -> bytes:
    """The chunk index record of a chunk (opcode, length and fields, as the MCAP spec lays them
    out; the tests hold it to the `mcap` library's ``ChunkIndex.write``)."""
    offsets = b"".join([_INDEX_OFFSET(c, o) for c, o in index_offsets.items()])
    body = 8 * 4 + 4 + len(offsets) + 8 + 4 + len(compression) + 16
    head = _CHUNK_INDEX_HEAD(
        Opcode.CHUNK_INDEX, body, start_ns, end_ns, offset, length, len(offsets)
    )
    tail = _CHUNK_INDEX_TAIL(index_length, len(compression))
    return head + offsets + tail + compression + _SIZES(compressed_size, uncompressed_size)


class ChunkedWriter:
    """Write an MCAP file record by record; messages go into compressed chunks.

    Parameters
    ----------
    stream : binary file object
        Written sequentially; ``flush`` is called after each chunk (crash safety).
    chunk_size : int
        Uncompressed bytes of messages a chunk should hold (the caller cuts the chunks).
    compression : {"zstd", "lz4", ""}
    zstd_level : int
        zstd level; 3 is the library default, 1 is faster for a few per cent more bytes. At 1
        and below the hash table has 2**10 entries (:func:`zstd_compressor`).
    background : bool
        Compress and write full chunks in a worker thread. zstd releases the GIL, so on a
        machine with a second core the caller (the simulator) does not wait for compression;
        the bytes written are the same either way.
    """

    def __init__(
        self,
        stream: IO[bytes],
        chunk_size: int = 256 * 1024,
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
        self._zstd = zstd_compressor(zstd_level) if compression == "zstd" else None
        self._pos = 0
        self._schemas: list[Schema] = []
        self._channels: list[Channel] = []
        self._chunk_indexes: list[bytes] = []  # chunk index records, packed (chunk_index)
        self._attachment_indexes: list[AttachmentIndex] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self._counts: dict[int, int] = {}
        self._message_count = 0
        self._start_ns = -1
        self._end_ns = 0
        self.finished = False
        self._background = background
        self._queue: queue.Queue[tuple[bytes, _Index, int, int] | None] = queue.Queue(maxsize=8)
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
        self._write_record(channel)
        return ident

    def add_metadata(self, name: str, values: dict[str, str]) -> None:
        """Write a metadata record (indexed in the summary)."""
        self._sync()
        builder = RecordBuilder()
        Metadata(name=name, metadata=values).write(builder)
        data = builder.end()  # type: ignore[no-untyped-call]
        offset = self._pos
        self._write(data)
        self._metadata_indexes.append(MetadataIndex(offset=offset, length=len(data), name=name))
        self._stream.flush()

    def add_attachment(self, name: str, media_type: str, data: bytes, log_time_ns: int) -> None:
        """Write an attachment (indexed in the summary)."""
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

    def chunk(
        self,
        parts: Sequence[bytes | bytearray | memoryview | np.ndarray],
        index: _Index,
        start_ns: int,
        end_ns: int,
    ) -> None:
        """Write one chunk (or hand it to the worker): its message records, joined in order (any
        contiguous buffers), their message indexes by channel, and their first and last log
        time."""
        if self._error is not None:
            raise self._error
        raw = b"".join(parts)  # type: ignore[arg-type]  # numpy rows are contiguous buffers
        if not self._background:
            self._write_chunk(raw, index, start_ns, end_ns)
            return
        if self._worker is None:
            self._worker = threading.Thread(target=self._work, name="mcap-chunks", daemon=True)
            self._worker.start()
        self._queue.put((raw, index, start_ns, end_ns))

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
        """Wait until every chunk is on disk (before other records)."""
        if self._worker is not None:
            self._queue.join()
        if self._error is not None:
            raise self._error

    def _stop_worker(self) -> None:
        if self._worker is not None:
            self._queue.put(None)
            self._worker.join()
            self._worker = None

    def _write_chunk(self, raw: bytes, index: _Index, start_ns: int, end_ns: int) -> None:
        """Compress and write one chunk and its message indexes, and flush."""
        if self._zstd is not None:
            packed = self._zstd.compress(raw)
        elif self.compression == "lz4":
            packed = lz4.frame.compress(raw)
        else:
            packed = raw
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
        for channel_id, payload in index:
            count += len(payload) // 16
            self._counts[channel_id] += len(payload) // 16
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
            chunk_index(
                start_ns,
                end_ns,
                chunk_offset,
                chunk_length,
                index_offsets,
                self._pos - index_start,
                comp,
                len(packed),
                len(raw),
            )
        )
        self._stream.flush()

    # --- end ----------------------------------------------------------------------------------

    def finish(self) -> None:
        """Wait for the chunks, then write the data end, summary, summary offsets and footer."""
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
        if self._chunk_indexes:  # packed already: the library's record costs 12 us a chunk
            start = builder.count
            builder.write(b"".join(self._chunk_indexes))  # type: ignore[no-untyped-call]
            offsets.append(
                SummaryOffset(
                    group_opcode=Opcode.CHUNK_INDEX,
                    group_start=summary_start + start,
                    group_length=builder.count - start,
                )
            )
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
