"""Files that are not run logs are refused quickly with an error naming the file and the problem."""

from __future__ import annotations

import struct
from pathlib import Path

import pytest
from runlog_util import write_synthetic

from weed_core.runlog import (
    CorruptLogError,
    EmptyLogError,
    LogTooLargeError,
    NotMcapError,
    RunLogError,
    iter_events,
    read_run,
    summarize_log,
)
from weed_core.runlog.mcap_records import MAGIC


def _header() -> bytes:
    body = struct.pack("<I", 0) + struct.pack("<I", 4) + b"evil"
    return MAGIC + struct.pack("<BQ", 1, len(body)) + body


def _expect(path: Path, cls: type[RunLogError], words: str, unreadable: bool = True) -> RunLogError:
    with pytest.raises(cls) as info:
        read_run(path)
    err = info.value
    assert str(path) in str(err) and words in str(err), str(err)
    if unreadable:
        with pytest.raises(RunLogError):
            summarize_log(path)
    return err


def test_a_text_file_is_not_mcap(tmp_path: Path) -> None:
    path = tmp_path / "notes.mcap"
    path.write_text("hello, this is not a log\n")
    _expect(path, NotMcapError, "not an MCAP file")


def test_an_empty_file_is_not_mcap(tmp_path: Path) -> None:
    path = tmp_path / "empty.mcap"
    path.write_bytes(b"")
    _expect(path, NotMcapError, "not an MCAP file")


def test_a_missing_file_names_itself(tmp_path: Path) -> None:
    _expect(tmp_path / "nowhere.mcap", RunLogError, "cannot open")


def test_magic_then_garbage_is_corrupt(tmp_path: Path) -> None:
    path = tmp_path / "garbage.mcap"
    path.write_bytes(MAGIC + bytes(range(256)) * 40)
    _expect(path, CorruptLogError, "corrupt record")


def test_a_chunk_claiming_a_terabyte_is_refused_without_allocating_it(tmp_path: Path) -> None:
    path = tmp_path / "bomb.mcap"
    comp = b"zstd"
    body = struct.pack("<QQQI", 0, 1, 10**12, 0) + struct.pack("<I", 4) + comp
    body += struct.pack("<Q", 16) + b"\x00" * 16
    path.write_bytes(_header() + struct.pack("<BQ", 6, len(body)) + body)
    err = _expect(path, LogTooLargeError, "over the limit")
    assert "chunk" in str(err)


def test_a_record_longer_than_the_file_is_a_cut_not_a_read(tmp_path: Path) -> None:
    path = tmp_path / "long.mcap"
    path.write_bytes(_header() + struct.pack("<BQ", 3, 2**62) + b"\x00" * 32)
    # a record running past the end is what a crash leaves: nothing before it, so no run
    _expect(path, EmptyLogError, "no run in this log", unreadable=False)
    assert summarize_log(path)["truncated"]


def test_a_huge_file_is_refused_by_its_size_before_reading(tmp_path: Path) -> None:
    path = tmp_path / "huge.mcap"
    with path.open("wb") as f:
        f.write(MAGIC)
        f.truncate(5 * 1024**3)  # sparse: costs no disk
    _expect(path, LogTooLargeError, "the file is")


def test_a_small_size_limit_is_respected(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    write_synthetic(path, duration_s=10.0)
    with pytest.raises(LogTooLargeError, match="over the limit of 1000 bytes"):
        read_run(path, max_bytes=1000)
    with pytest.raises(LogTooLargeError):
        list(iter_events(path, max_bytes=1000))


def test_a_valid_log_with_a_flipped_byte_inside_a_chunk_is_corrupt(tmp_path: Path) -> None:
    path = tmp_path / "flipped.mcap"
    write_synthetic(path, duration_s=30.0)
    data = bytearray(path.read_bytes())
    # the first chunk's compressed payload starts shortly after the first chunk record opcode
    at = data.index(b"zstd") + 4 + 8 + 100
    data[at : at + 64] = b"\xff" * 64
    path.write_bytes(bytes(data))
    # the summary is still intact, so only reading the chunk finds the damage
    _expect(path, CorruptLogError, "corrupt record", unreadable=False)


def test_an_mcap_with_only_unrelated_topics_has_no_run(tmp_path: Path) -> None:
    from mcap.writer import Writer

    path = tmp_path / "other.mcap"
    with path.open("wb") as f:
        w = Writer(f)
        w.start()
        sid = w.register_schema("foo.Bar", "jsonschema", b"{}")
        cid = w.register_channel("/foo", "json", sid)
        w.add_message(cid, 1, b'{"a":1}', 1)
        w.finish()
    _expect(path, EmptyLogError, "no origin", unreadable=False)
    assert summarize_log(path)["topics"]["/foo"]["count"] == 1


def test_the_error_message_is_written_by_the_class() -> None:
    err = LogTooLargeError("x.mcap", "the file", 10, 5)
    assert str(err) == "x.mcap: the file is 10 bytes, over the limit of 5 bytes"
    assert err.path == "x.mcap" and isinstance(err, RunLogError)
