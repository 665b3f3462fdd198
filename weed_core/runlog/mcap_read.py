"""A guarded, streaming MCAP reader: summary and chunk index when present, a linear scan otherwise.

Why not only the `mcap` library's reader: a run log comes from uploads too, and the library trusts
record lengths (a chunk that claims a terabyte is allocated), and it needs the footer (a crashed
run has none). This reader checks every length against the file and a limit before it reads or
decompresses anything, recovers files cut short by a crash (everything up to the last complete
record), and decompresses only the chunks that hold the wanted channels in the wanted time window.
It knows nothing of message encodings: it yields raw message bytes. Finding out what a file holds
(summary, index, attachments, or a linear scan) is its base :class:`McapIndex`'s part
(:mod:`weed_core.runlog.mcap_index`); reading chunks and their messages is this module's.
"""

from __future__ import annotations

import io
import os
import struct
import zlib
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

import lz4.frame
import zstandard

from weed_core.runlog.errors import CorruptLogError, LogTooLargeError, NotMcapError, RunLogError
from weed_core.runlog.mcap_index import MAX_RECORD_BYTES, McapIndex
from weed_core.runlog.mcap_records import (
    MAGIC,
    MSG,
    OP_CHANNEL,
    OP_CHUNK,
    OP_FOOTER,
    OP_LEN,
    OP_MESSAGE,
    OP_SCHEMA,
    ChannelInfo,
    ChunkInfo,
    Contents,
    Cursor,
)

MAX_FILE_BYTES = 4 * 1024**3
# A chunk's decompressed size: ours are 256 KiB, the mcap and rosbag2 writers' about 1 MiB. The
# walk over a chunk's records costs CPU per record, so this also bounds the time one chunk takes.
MAX_CHUNK_BYTES = 64 * 1024**2
MAX_DECOMPRESSED_BYTES = 4 * 1024**3  # all chunks decompressed by one McapFile together
_MSG_HEAD = 22  # channel id, sequence, log time, publish time
# opcode, record length, then a message's channel id, sequence and log time (23 bytes)
_RECORD_MSG = struct.Struct("<BQHIQ").unpack_from


def _stray_record(path: str, offset: int, op: int) -> CorruptLogError:
    """Refuse a record a chunk may not hold (a chunk of zeros is a run of opcode-0 records).

    Only schemas, channels and messages belong in a chunk (MCAP spec); walking millions of
    empty records of any other kind is how a small file would cost seconds of CPU.
    """
    return CorruptLogError(
        path,
        offset,
        f"a record with opcode {op:#04x} inside a chunk (only schemas, channels "
        "and messages belong there)",
    )


Window = tuple[int, int]  # log times lo <= t <= hi, ns
Select = Callable[[ChannelInfo], "Window | None"]


@dataclass
class Group:
    """The messages of one channel in one chunk that fall in its window, in file order."""

    channel: ChannelInfo
    times: list[int] = field(default_factory=list)
    payloads: list[bytes] = field(default_factory=list)


@dataclass
class Batch:
    """What one chunk holds for the caller: its groups, and its records for a file-order read."""

    groups: list[Group]
    records: bytes
    offset: int


class McapFile(McapIndex):
    """An MCAP file opened for reading; use as a context manager.

    Raises :class:`RunLogError` subclasses for files that are not MCAP, too large, or corrupt.
    """

    def __init__(
        self,
        path: str | Path,
        max_bytes: int = MAX_FILE_BYTES,
        max_chunk_bytes: int = MAX_CHUNK_BYTES,
        max_decompressed_bytes: int = MAX_DECOMPRESSED_BYTES,
    ) -> None:
        self.path = str(path)
        self.max_chunk_bytes = max_chunk_bytes
        self.max_decompressed_bytes = max_decompressed_bytes
        self.decompressed_bytes = 0  # what the chunks read so far hold, decompressed
        try:
            self.size = os.stat(self.path).st_size
        except OSError as exc:
            raise RunLogError(self.path, f"cannot open: {exc.strerror or exc}") from exc
        if self.size > max_bytes:
            raise LogTooLargeError(self.path, "the file", self.size, max_bytes)
        self._f: IO[bytes] = open(self.path, "rb")  # noqa: SIM115
        try:
            head = self._f.read(8)
            if head != MAGIC:
                raise NotMcapError(self.path, head)
            self.contents = Contents()
            if not self._read_summary():
                self.contents = Contents()
                self._scan()
        except BaseException:
            self._f.close()
            raise

    def close(self) -> None:
        """Close the file."""
        self._f.close()

    def __enter__(self) -> McapFile:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- messages -------------------------------------------------------------------------------

    def _chunk_records(self, chunk: ChunkInfo) -> bytes:
        """Return the decompressed records of a chunk (bounded by its declared size)."""
        op, length = self._record_header(chunk.offset, self.max_chunk_bytes + 1024)
        if op != OP_CHUNK:
            raise CorruptLogError(self.path, chunk.offset, f"opcode {op} where a chunk should be")
        cur = Cursor(self.path, self._read_at(chunk.offset + 9, length), chunk.offset)
        cur.u64(), cur.u64()
        usize = cur.u64()
        # the record, not the index, says what decompression will produce: check both
        if usize > self.max_chunk_bytes:
            raise LogTooLargeError(
                self.path, f"the chunk at byte {chunk.offset}", usize, self.max_chunk_bytes
            )
        if usize != chunk.uncompressed_size:
            raise CorruptLogError(
                self.path,
                chunk.offset,
                f"the chunk says it holds {usize} bytes, its index says {chunk.uncompressed_size}",
            )
        if self.decompressed_bytes + usize > self.max_decompressed_bytes:
            raise LogTooLargeError(
                self.path,
                "the decompressed content",
                self.decompressed_bytes + usize,
                self.max_decompressed_bytes,
            )
        self.decompressed_bytes += usize
        crc = cur.u32()
        compression = cur.string()
        packed = cur.raw(cur.u64())
        try:
            if compression == "":
                out = packed
            elif compression == "zstd":
                reader = zstandard.ZstdDecompressor().stream_reader(io.BytesIO(packed))
                out = reader.read(usize + 1)
            elif compression == "lz4":
                out = lz4.frame.LZ4FrameDecompressor().decompress(packed, max_length=usize + 1)
            else:
                raise CorruptLogError(
                    self.path, chunk.offset, f"unknown compression {compression!r}"
                )
        except (zstandard.ZstdError, RuntimeError, ValueError) as exc:
            raise CorruptLogError(self.path, chunk.offset, f"{compression} data: {exc}") from exc
        if len(out) != usize:
            raise CorruptLogError(
                self.path, chunk.offset, f"chunk holds {len(out)} bytes, its header says {usize}"
            )
        if crc and zlib.crc32(out) != crc:
            raise CorruptLogError(self.path, chunk.offset, "chunk CRC does not match its data")
        return out

    def iter_messages(
        self,
        topics: set[str] | None = None,
        start_ns: int | None = None,
        end_ns: int | None = None,
    ) -> Iterator[tuple[ChannelInfo, int, bytes]]:
        """Yield (channel, log time ns, data) for the topics, in file order, within the window.

        Chunks whose index says they hold none of the wanted channels, or lie outside the window,
        are not read at all.
        """
        c = self.contents
        lo = -1 if start_ns is None else start_ns
        hi = 2**64 if end_ns is None else end_ns
        wanted: set[int] | None = None
        if topics is not None and c.indexed:
            wanted = {ch.id for ch in c.channels.values() if ch.topic in topics}
            if not wanted:
                return
        if c.loose_messages:
            yield from self._iter_linear(topics, lo, hi)
            return
        for chunk in c.chunks:
            if chunk.end_ns < lo or chunk.start_ns > hi:
                continue
            if wanted is not None and chunk.channels is not None and not wanted & chunk.channels:
                continue
            yield from self._iter_records(self._chunk_records(chunk), chunk.offset, topics, lo, hi)

    def _iter_records(
        self, data: bytes, offset: int, topics: set[str] | None, lo: int, hi: int
    ) -> Iterator[tuple[ChannelInfo, int, bytes]]:
        c = self.contents
        pos, n = 0, len(data)
        view = memoryview(data)
        keep: dict[int, ChannelInfo | None] = {}
        while pos + 9 <= n:
            op, length = OP_LEN(data, pos)
            end = pos + 9 + length
            if end > n:
                raise CorruptLogError(self.path, offset, "a record runs past its chunk's end")
            if op == OP_MESSAGE:
                if length < _MSG_HEAD:
                    raise CorruptLogError(self.path, offset, "a message record is too short")
                cid, _seq, t_ns, _pub = MSG(data, pos + 9)
                if cid in keep:
                    ch = keep[cid]
                else:
                    info = c.channels.get(cid)
                    ch = keep[cid] = (
                        info if info and (topics is None or info.topic in topics) else None
                    )
                if ch is not None and lo <= t_ns <= hi:
                    yield ch, t_ns, bytes(view[pos + 31 : end])
            elif op in (OP_SCHEMA, OP_CHANNEL):
                keep.pop(self._define(op, view[pos + 9 : end], offset), None)
            else:
                raise _stray_record(self.path, offset, op)
            pos = end

    def iter_batches(self, select: Select, lo: int, hi: int) -> Iterator[Batch]:
        """Yield, chunk by chunk, the messages of the channels ``select`` gives a window to.

        ``select(channel)`` returns the channel's window (lo, hi) in log time ns, or None for a
        channel not wanted; ``lo``/``hi`` bound every window (a chunk outside them is not read,
        nor is a chunk whose index says it holds no wanted channel in its window). The file
        must hold its messages in chunks (``contents.loose_messages`` false).
        """
        c = self.contents
        if c.loose_messages:
            raise ValueError("iter_batches reads chunked files only")
        windows: dict[int, Window | None] = {}

        def window(cid: int) -> Window | None:
            if cid in windows:
                return windows[cid]
            ch = c.channels.get(cid)
            if ch is None:  # perhaps defined by a later record: ask again then
                return None
            w = windows[cid] = select(ch)
            return w

        for chunk in c.chunks:
            if chunk.end_ns < lo or chunk.start_ns > hi:
                continue
            if c.indexed and chunk.channels is not None:
                spans = [window(cid) for cid in chunk.channels]
                if not any(w and chunk.end_ns >= w[0] and chunk.start_ns <= w[1] for w in spans):
                    continue
            data = self._chunk_records(chunk)
            yield Batch(self._group_records(data, chunk.offset, window), data, chunk.offset)

    def _group_records(
        self, data: bytes, offset: int, window: Callable[[int], Window | None]
    ) -> list[Group]:
        """Sort the messages of decompressed chunk records into groups per wanted channel.

        The hot loop of the reader: one ``struct`` call per record, two appends per message.
        """
        groups: dict[int, Group] = {}
        # channel id -> (lo, hi, append time, append payload), or None when not wanted
        keep: dict[int, tuple[int, int, Callable[[int], None], Callable[[bytes], None]] | None]
        keep = {}
        pos, n = 0, len(data)
        last = n - 23  # the last offset where a record header and a message header both fit
        view = memoryview(data)
        unpack = _RECORD_MSG
        while pos + 9 <= n:
            if pos <= last:
                op, length, cid, _seq, t_ns = unpack(data, pos)
                end = pos + 9 + length
                if op == OP_MESSAGE and length >= _MSG_HEAD and end <= n:  # the common case
                    try:
                        k = keep[cid]
                    except KeyError:
                        k = keep[cid] = self._keep(cid, groups, window)
                    if k is not None and k[0] <= t_ns <= k[1]:
                        k[2](t_ns)
                        k[3](data[pos + 31 : end])
                    pos = end
                    continue
            else:
                op, length = OP_LEN(data, pos)
                end = pos + 9 + length
            if end > n:
                raise CorruptLogError(self.path, offset, "a record runs past its chunk's end")
            if op == OP_MESSAGE:
                raise CorruptLogError(self.path, offset, "a message record is too short")
            if op in (OP_SCHEMA, OP_CHANNEL):
                keep.pop(self._define(op, view[pos + 9 : end], offset), None)
            else:
                raise _stray_record(self.path, offset, op)
            pos = end
        return list(groups.values())

    def _keep(
        self, cid: int, groups: dict[int, Group], window: Callable[[int], Window | None]
    ) -> tuple[int, int, Callable[[int], None], Callable[[bytes], None]] | None:
        ch = self.contents.channels.get(cid)
        w = window(cid) if ch is not None else None
        if ch is None or w is None:
            return None
        g = groups.get(cid)
        if g is None:
            g = groups[cid] = Group(ch)
        return w[0], w[1], g.times.append, g.payloads.append

    def batch_messages(self, batch: Batch) -> Iterator[tuple[ChannelInfo, int, bytes]]:
        """Yield every message of a batch's chunk in file order (all channels, any time)."""
        yield from self._iter_records(batch.records, batch.offset, None, -1, 2**64)

    def _iter_linear(
        self, topics: set[str] | None, lo: int, hi: int
    ) -> Iterator[tuple[ChannelInfo, int, bytes]]:
        """Yield messages of a file whose messages lie outside chunks too (rare writers)."""
        chunks = {k.offset: k for k in self.contents.chunks}
        pos = 8
        while pos + 9 <= self.size:
            op, length = OP_LEN(self._read_at(pos, 9))
            if pos + 9 + length > self.size or op == OP_FOOTER:
                return
            if length > MAX_RECORD_BYTES and op != OP_CHUNK:
                raise LogTooLargeError(
                    self.path, f"the record at byte {pos}", length, MAX_RECORD_BYTES
                )
            if op == OP_CHUNK:
                data = self._chunk_records(chunks[pos])
                yield from self._iter_records(data, pos, topics, lo, hi)
            elif op in (OP_MESSAGE, OP_SCHEMA, OP_CHANNEL):
                record = self._read_at(pos, 9 + length)
                yield from self._iter_records(record, pos, topics, lo, hi)
            pos += 9 + length
