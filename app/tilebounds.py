"""Limits of reading a user's imagery pack: bounded inflation, bounded directories, SQL deadlines.

An imagery pack is a file someone uploaded, read on every tile request: a 20 KB PMTiles whose
root directory inflated to millions of entries was accepted after 49 s and then cost 26 s and
+390 MB per tile; gzip metadata inflated to +860 MB; a gzip "png" tile to 400 MB per GET; an
MBTiles whose ``tiles`` was a recursive VIEW never finished its first query. Here everything
that inflates stops at a cap while it inflates (``zlib`` with ``max_length``), a PMTiles
directory is parsed only after its entry count is checked, and every SQLite statement on a
pack runs under a deadline (a progress handler that aborts it).

The PMTiles directory layout (varint count, then tile-id deltas, run lengths, lengths and
offsets, each as a column) is parsed here rather than by ``pmtiles.tile.deserialize_directory``,
which inflates without a bound and builds every entry before anyone can count them.
"""

from __future__ import annotations

import io
import sqlite3
import time
import zlib
from collections.abc import Callable

from pmtiles.tile import Entry

MAX_TILE_BYTES = 4 * 1024**2  # one tile as stored and as inflated (a 512 px WebP is ~0.3 MB)
MAX_DIRECTORY_BYTES = 8 * 1024**2  # one PMTiles directory, inflated
MAX_DIRECTORY_ENTRIES = 262_144  # entries of one PMTiles directory (leaves hold ~4k-60k)
MAX_ROOT_BYTES = 16_384 - 127  # the PMTiles v3 spec: header and root fit in the first 16 KiB
MAX_METADATA_BYTES = 1024**2  # PMTiles JSON metadata, inflated; MBTiles: one value we read
CHECK_DEADLINE_S = 5.0  # all the statements of a pack's check at upload or start, together
TILE_DEADLINE_S = 1.0  # the statement that reads one tile


class TooLargeError(ValueError):
    """What was read or inflated passed a cap; the message names it and the cap."""


_STEP = 256 * 1024  # inflated bytes per step: a bomb is stopped having made at most the cap


def inflate(data: bytes, limit: int, what: str, gzip_wrapped: bool = True) -> bytes:
    """Inflate gzip (or zlib) ``data``, refusing as soon as the output would pass ``limit``.

    The output grows in steps into one buffer (no buffer of ``limit`` bytes is asked for up
    front, nor copied while it grows), so a refused bomb costs what it inflated so far.
    """
    d = zlib.decompressobj(zlib.MAX_WBITS | (16 if gzip_wrapped else 32))
    out = bytearray()
    pending = data
    try:
        while not d.eof:
            chunk = d.decompress(pending, _STEP)
            pending = d.unconsumed_tail
            if not chunk and not pending:
                break  # input ends before the stream does: what came out is all there is
            out += chunk
            if len(out) > limit:
                raise TooLargeError(f"{what} inflates to more than {limit} bytes, over the limit")
    except zlib.error as exc:
        raise ValueError(f"{what} is not valid gzip ({exc})") from None
    return bytes(out)


def _varint(b: io.BytesIO) -> int:
    shift = result = 0
    while True:
        byte = b.read(1)
        if not byte:
            raise ValueError("a PMTiles directory ends inside a number")
        result |= (byte[0] & 0x7F) << shift
        if not byte[0] & 0x80:
            return result
        shift += 7
        if shift > 63:
            raise ValueError("a PMTiles directory holds a number over 64 bits")


def directory(raw: bytes, what: str) -> list[Entry]:
    """Parse an inflated PMTiles directory, refusing more entries than the bytes or cap allow."""
    b = io.BytesIO(raw)
    n = _varint(b)
    # Each entry takes at least four bytes (one per column): a count beyond that is a lie.
    if n > MAX_DIRECTORY_ENTRIES or 4 * n > len(raw):
        raise TooLargeError(
            f"{what} declares {n} entries; the limit is {MAX_DIRECTORY_ENTRIES} "
            f"(and its {len(raw)} bytes hold at most {len(raw) // 4})"
        )
    entries: list[Entry] = []
    last = 0
    for _ in range(n):
        last += _varint(b)
        entries.append(Entry(last, 0, 0, 0))
    for e in entries:
        e.run_length = _varint(b)
    for e in entries:
        e.length = _varint(b)
    for i, e in enumerate(entries):
        tmp = _varint(b)
        e.offset = entries[i - 1].offset + entries[i - 1].length if i and tmp == 0 else tmp - 1
    return entries


class Deadline:
    """A progress handler that aborts a SQLite statement running past its deadline."""

    def __init__(self, db: sqlite3.Connection) -> None:
        self._until = 0.0
        db.set_progress_handler(self._tick, 10_000)  # every 10k virtual machine steps

    def _tick(self) -> int:
        return 1 if time.monotonic() > self._until else 0

    def run(self, seconds: float, query: Callable[[], object]) -> object:
        """Run ``query()`` with ``seconds`` to finish; TimeoutError when it is aborted."""
        self._until = time.monotonic() + seconds
        try:
            return query()
        except sqlite3.OperationalError as exc:
            if "interrupt" in str(exc):
                raise TimeoutError(f"a query took longer than {seconds:g} s") from None
            raise
        finally:
            self._until = 0.0
