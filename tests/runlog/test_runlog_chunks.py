"""How a batch becomes chunks: by time, topic after topic, with message indexes that point at
the right records (Foxglove seeks with them; the `mcap` library's reader does not read them)."""

from __future__ import annotations

import io
import itertools
import struct
from pathlib import Path

import numpy as np
import pytest
import zstandard
from mcap.data_stream import RecordBuilder
from mcap.records import Channel, Chunk, ChunkIndex, MessageIndex
from mcap.stream_reader import StreamReader
from runlog_util import write_synthetic

from weed_core.runlog import batch
from weed_core.runlog.mcap_write import MESSAGE_HEADER, chunk_index

_MESSAGE = struct.Struct("<BQHIQQ")


def _rows(channel: int, times: list[int], width: int) -> batch.Rows:
    """Records of ``width`` bytes of data each, the data naming the channel and the time."""
    rows = np.zeros((len(times), MESSAGE_HEADER.size + width), dtype=np.uint8)
    for i, t in enumerate(times):
        data = f"{channel}@{t}".encode().ljust(width)
        record = MESSAGE_HEADER.pack(5, 22 + width, channel, 0, t, t) + data
        rows[i] = np.frombuffer(record, dtype=np.uint8)
    return batch.Rows(rows, np.array(times, dtype=np.int64), rows.shape[1])


def _record(channel: int, t: int, data: bytes) -> bytes:
    return MESSAGE_HEADER.pack(5, 22 + len(data), channel, 0, t, t) + data


def _messages(raw: bytes) -> list[tuple[int, int, int]]:
    """(offset, channel, log time) of each message record of a chunk, in order."""
    out, pos = [], 0
    while pos < len(raw):
        op, length, channel, _seq, t, _pub = _MESSAGE.unpack_from(raw, pos)
        assert op == 5
        out.append((pos, channel, t))
        pos += 9 + length
    assert pos == len(raw)
    return out


def _layout(
    blocks: list[tuple[int, batch.Rows]], extras: list[tuple[int, int, bytes]], size: int
) -> list[tuple[bytes, batch.Chunk]]:
    times = [b.times for _, b in blocks] + [np.array([e[1] for e in extras], dtype=np.int64)]
    sizes = [np.full(len(b.times), b.size) for _, b in blocks]
    sizes.append(np.array([len(e[2]) for e in extras], dtype=np.int64))
    cut = batch.windows(times, sizes, size)
    out = []
    for chunk in batch.chunks(blocks, extras, cut):
        out.append((b"".join(chunk.parts), chunk))  # type: ignore[arg-type]
    return out


def test_chunks_cut_by_time_and_hold_each_topic_in_a_block() -> None:
    state = _rows(1, list(range(0, 100_000, 100)), 40)  # 1000 records of 71 bytes
    gps = _rows(2, list(range(50, 100_000, 500)), 60)  # 200 of 91
    extras = [(3, t, _record(3, t, b'{"camera":%d}' % t)) for t in (0, 33_333, 99_999)]
    got = _layout([(1, state), (2, gps)], extras, 8192)
    total = 1000 * 71 + 200 * 91 + sum(len(e[2]) for e in extras)
    assert sum(len(raw) for raw, _ in got) == total
    assert 10 <= len(got) <= 11
    seen: dict[int, list[int]] = {1: [], 2: [], 3: []}
    for (raw, chunk), nxt in itertools.zip_longest(got, got[1:]):
        messages = _messages(raw)
        # the blocks, then the extras: one run of records per channel
        channels = [c for c, _ in itertools.groupby(m[1] for m in messages)]
        assert channels == sorted(channels) and len(channels) == len(set(channels))
        times = [m[2] for m in messages]
        assert (chunk.start_ns, chunk.end_ns) == (min(times), max(times))
        if nxt is not None:
            assert chunk.end_ns < nxt[1].start_ns
            assert len(raw) >= 8192 - 71 - 91  # less the next chunk's first instant at most
        for _, channel, t in messages:
            seen[channel].append(t)
        # each index pair points at its record
        at = {off: (channel, t) for off, channel, t in messages}
        indexed = 0
        for channel, payload in chunk.index:
            pairs = np.frombuffer(payload, dtype="<u8").reshape(-1, 2)
            for t, off in pairs.tolist():
                assert at[off] == (channel, t)
            indexed += len(pairs)
        assert indexed == len(messages)
    assert seen[1] == state.times.tolist() and seen[2] == gps.times.tolist()
    assert seen[3] == [0, 33_333, 99_999]


def test_a_topic_whose_times_go_back_is_ordered_by_chunk_and_kept_stable() -> None:
    # an imported log's topic may come out of order: each chunk still holds the messages of its
    # window, in the order they came
    times = [5_000, 100, 9_000, 200, 5_000, 9_500, 300]
    block = _rows(4, times, 200)
    clock = _rows(1, list(range(0, 10_000, 10)), 10)
    got = _layout([(1, clock), (4, block)], [], 4096)
    assert len(got) > 3
    by_chunk = []
    for raw, chunk in got:
        mine = [t for _, channel, t in _messages(raw) if channel == 4]
        assert all(chunk.start_ns <= t <= chunk.end_ns for t in mine)
        by_chunk.append(mine)
    flat = [t for part in by_chunk for t in part]
    assert sorted(flat) == sorted(times)
    assert flat == sorted(times, key=lambda t: next(i for i, p in enumerate(by_chunk) if t in p))


def test_an_empty_batch_makes_no_chunk() -> None:
    assert _layout([(1, batch.EMPTY)], [], 4096) == []


@pytest.mark.parametrize(
    ("offsets", "compression"), [({1: 100, 7: 2**40}, "zstd"), ({}, ""), ({3: 5}, "lz4")]
)
def test_chunk_index_records_are_the_mcap_librarys(
    offsets: dict[int, int], compression: str
) -> None:
    fields = dict(
        message_start_time=11,
        message_end_time=2**62,
        chunk_start_offset=33,
        chunk_length=44,
        message_index_offsets=offsets,
        message_index_length=55,
        compression=compression,
        compressed_size=66,
        uncompressed_size=77,
    )
    builder = RecordBuilder()
    ChunkIndex(**fields).write(builder)  # type: ignore[arg-type]
    mine = chunk_index(11, 2**62, 33, 44, offsets, 55, compression.encode(), 66, 77)
    assert mine == builder.end()  # type: ignore[no-untyped-call]


def test_the_message_indexes_of_a_written_log_point_at_their_messages(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    write_synthetic(path, duration_s=400.0)  # two batches of states
    data = path.read_bytes()
    chunks: list[Chunk] = []
    indexes: dict[int, list[MessageIndex]] = {}
    channels: dict[int, str] = {}
    for record in StreamReader(io.BytesIO(data), emit_chunks=True).records:
        if isinstance(record, Chunk):
            chunks.append(record)
            indexes[len(chunks) - 1] = []
        elif isinstance(record, MessageIndex):
            indexes[len(chunks) - 1].append(record)
        elif isinstance(record, Channel):
            channels[record.id] = record.topic
    assert len(chunks) > 5
    total = 0
    for k, chunk in enumerate(chunks):
        raw = zstandard.ZstdDecompressor().decompress(
            chunk.data, max_output_size=chunk.uncompressed_size
        )
        at = {off: (channel, t) for off, channel, t in _messages(raw)}
        pairs = [(i.channel_id, t, off) for i in indexes[k] for t, off in i.records]
        assert len(pairs) == len(at)
        assert all(at[off] == (channel, t) for channel, t, off in pairs)
        assert min(t for _, t, _ in pairs) == chunk.message_start_time
        assert max(t for _, t, _ in pairs) == chunk.message_end_time
        total += len(pairs)
    assert "/robot/pose" in channels.values() and total > 400 * 30
