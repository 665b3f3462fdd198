"""Small hostile files (issue 12 case 2) refused before anything large is allocated.

Time and memory are measured by ``bench/bench_hostile_logs.py``; here each file is checked to be
refused with the right error. The memory check (tracemalloc) is an allocation bound, not a
timing: a reader that decompressed the claimed size would allocate it.
"""

from __future__ import annotations

import tracemalloc
from pathlib import Path

import pytest

from tests.mcap_forge import (
    MiB,
    record_claims_more_than_index,
    zip_bomb,
    zip_many_entries,
    zstd_zero_chunk,
)
from weed_core.runlog import CorruptLogError, LogTooLargeError, RunLogError, read_run
from weed_core.runlog.foreign import load_log
from weed_core.runlog.foreign.safezip import unpack


def _peak_mib(fn: object) -> float:
    tracemalloc.start()
    try:
        fn()  # type: ignore[operator]
    finally:
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    return peak / MiB


def test_a_chunk_record_claiming_a_gibibyte_over_a_small_index_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "liar.mcap"
    offset = record_claims_more_than_index(path)
    assert path.stat().st_size < 200_000

    def read() -> None:
        with pytest.raises(LogTooLargeError, match=f"the chunk at byte {offset} is 1073741824"):
            read_run(path)

    assert _peak_mib(read) < 20


def test_a_chunk_record_disagreeing_with_its_index_is_corrupt(tmp_path: Path) -> None:
    path = tmp_path / "liar.mcap"
    offset = record_claims_more_than_index(path, claimed=2 * MiB)  # under the cap, but a lie
    with pytest.raises(CorruptLogError, match="its index says"):
        read_run(path)
    assert offset > 0


def test_a_zstd_chunk_of_256_mib_of_zeros_without_index_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "bomb.mcap"
    zstd_zero_chunk(path)
    assert path.stat().st_size < 20_000

    def read() -> None:
        with pytest.raises(LogTooLargeError, match="268435456 bytes, over the limit"):
            read_run(path)

    assert _peak_mib(read) < 20


def test_zeros_under_the_cap_are_refused_at_the_first_record(tmp_path: Path) -> None:
    path = tmp_path / "zeros.mcap"
    zstd_zero_chunk(path, 60 * MiB)
    with pytest.raises(CorruptLogError, match="opcode 0x00 inside a chunk"):
        read_run(path)


def test_the_total_decompressed_bytes_of_a_read_are_capped(tmp_path: Path) -> None:
    from weed_core.runlog import McapRecorder
    from weed_core.runlog.mcap_read import McapFile
    from weed_core.runlog.synthetic import synthetic_run

    path = tmp_path / "ok.mcap"
    with McapRecorder(path, chunk_size=64 * 1024, background=False) as rec:
        synthetic_run(rec, 20.0, 0)
    with McapFile(path) as f:
        assert sum(1 for _ in f.iter_messages()) > 1000  # readable under the default cap
    with McapFile(path, max_decompressed_bytes=100_000) as f, pytest.raises(LogTooLargeError):
        for _ in f.iter_messages():
            pass


def test_a_zip_bomb_is_stopped_while_inflating(tmp_path: Path) -> None:
    path = tmp_path / "bomb.zip"
    zip_bomb(path)
    assert path.stat().st_size < 200_000
    out = tmp_path / "out"
    with pytest.raises(RunLogError, match="inflates more than 200 times"):
        unpack("bomb.zip", path, out)
    written = sum(p.stat().st_size for p in out.rglob("*") if p.is_file())
    assert written < 20 * MiB
    with pytest.raises(RunLogError, match=r"bomb\.zip: .*inflates"):
        load_log(path, shown="bomb.zip", work_dir=tmp_path)
    assert not list(tmp_path.glob("weed-bag-*"))  # the unpacked part is gone


def test_a_zip_of_thousands_of_entries_is_refused_by_count(tmp_path: Path) -> None:
    path = tmp_path / "many.zip"
    zip_many_entries(path)
    with pytest.raises(
        LogTooLargeError, match="entry count is 5000 entries, over the limit of 1000 entries"
    ):
        unpack("many.zip", path, tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_a_zip_over_the_total_size_is_refused(tmp_path: Path) -> None:
    import zipfile

    path = tmp_path / "big.zip"
    with zipfile.ZipFile(path, "w", zipfile.ZIP_STORED) as z:
        for i in range(3):
            z.writestr(f"bag/part{i}", bytes(3 * MiB))
    with pytest.raises(LogTooLargeError, match="uncompressed content"):
        unpack("big.zip", path, tmp_path / "out", max_total_bytes=5 * MiB)


def test_a_symlink_entry_is_refused(tmp_path: Path) -> None:
    import zipfile

    path = tmp_path / "link.zip"
    info = zipfile.ZipInfo("bag/metadata.yaml")
    info.external_attr = 0o120777 << 16  # a symbolic link, as zip -y stores one
    with zipfile.ZipFile(path, "w") as z:
        z.writestr(info, "/etc/passwd")
    with pytest.raises(RunLogError, match="is a symbolic link"):
        unpack("link.zip", path, tmp_path / "out")
