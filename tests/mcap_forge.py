"""Forge hostile MCAP files and zips at test time (no committed blobs), for tests and bench.

Each function writes a small file that would cost gigabytes or seconds to a reader that trusted
it: a chunk whose record claims more than its index, a zstd chunk of zeros without an index, a
zip that inflates a thousandfold.
"""

from __future__ import annotations

import struct
import zipfile
from pathlib import Path

import zstandard

from weed_core.runlog import McapRecorder
from weed_core.runlog.mcap_read import McapFile
from weed_core.runlog.synthetic import synthetic_run

MAGIC = b"\x89MCAP0\r\n"
MiB = 1024**2


def _record(op: int, body: bytes) -> bytes:
    return struct.pack("<BQ", op, len(body)) + body


def _string(s: str) -> bytes:
    data = s.encode()
    return struct.pack("<I", len(data)) + data


def header_record() -> bytes:
    """Return an MCAP header record (profile "", library "forge")."""
    return _record(0x01, _string("") + _string("forge"))


def record_claims_more_than_index(path: Path, claimed: int = 1024**3) -> int:
    """Write a valid log, then make its first chunk record claim ``claimed`` decompressed bytes.

    The chunk index in the summary still says the true size. Returns the chunk's offset.
    """
    with McapRecorder(path, chunk_size=64 * 1024, background=False) as rec:
        synthetic_run(rec, 20.0, 0)
    with McapFile(path) as f:
        offset = f.contents.chunks[0].offset
    data = bytearray(path.read_bytes())
    # chunk body: start time u64, end time u64, uncompressed size u64, ...
    struct.pack_into("<Q", data, offset + 9 + 16, claimed)
    path.write_bytes(bytes(data))
    return offset


def zstd_zero_chunk(path: Path, size: int = 256 * MiB) -> None:
    """Write an MCAP of one zstd chunk of ``size`` zero bytes, with no summary or footer."""
    comp = zstandard.ZstdCompressor(level=3).compressobj()
    zero = bytes(MiB)
    parts = [comp.compress(zero) for _ in range(size // MiB)]
    parts.append(comp.compress(bytes(size % MiB)))
    parts.append(comp.flush())
    packed = b"".join(parts)
    body = (
        struct.pack("<QQQI", 0, 10**9, size, 0)
        + _string("zstd")
        + struct.pack("<Q", len(packed))
        + packed
    )
    path.write_bytes(MAGIC + header_record() + _record(0x06, body))


def zip_bomb(path: Path, inflated: int = 64 * MiB) -> None:
    """Write a zip whose one entry inflates ``inflated`` zero bytes from a few KiB."""
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("bag/metadata.yaml", "rosbag2_bagfile_information: {}\n")
        with z.open("bag/bag_0.db3", "w") as out:
            zero = bytes(MiB)
            for _ in range(inflated // MiB):
                out.write(zero)


def zip_many_entries(path: Path, n: int = 5000) -> None:
    """Write a zip of ``n`` empty entries."""
    with zipfile.ZipFile(path, "w") as z:
        for i in range(n):
            z.writestr(f"bag/e{i}", b"")
