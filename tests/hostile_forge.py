"""Forge the hostile uploads of issue 24 at test time (no committed blobs), for tests and bench.

Each function writes a small file whose bytes become gigabytes or minutes to a reader that
trusts it: a ROS 1 bag with a 60,000-field message definition, a ROS 2 MCAP whose one message
is a sequence of millions of empty structs, MBTiles whose ``tiles`` is an endless recursive
view, PMTiles whose directory, metadata or tile inflates a thousandfold, a drive whose camera
took 13,000 x 13,000 PNGs, a zip of a bag folder with a 12 MB ``metadata.yaml``. The files are
written with the formats' own libraries (``rosbags``, ``mcap``, ``sqlite3``, ``pmtiles``)
where those can write them; the parts they refuse to write (a lying directory) by hand.
"""

from __future__ import annotations

import gzip
import random
import sqlite3
import struct
import zipfile
import zlib
from pathlib import Path
from typing import Any

from pmtiles.tile import Compression, TileType, serialize_header

from tests.rosbag_util import _Serialiser, drive_messages, write_mcap_ros2

MiB = 1024**2


def ros1_wide_definition(path: Path, fields: int = 60_000) -> None:
    """Write the drive as a ROS 1 bag plus a topic whose definition has ``fields`` fields."""
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores

    ser = _Serialiser(Stores.ROS1_NOETIC)
    text = "\n".join(f"float64 f{i}" for i in range(fields)) + "\n"
    conns: dict[str, Any] = {}
    with Writer(path) as w:
        wide = w.add_connection("/wide", "weed_test/msg/Wide", msgdef=text, md5sum="0" * 32)
        w.write(wide, 1_700_000_000 * 10**9, bytes(8 * fields))
        for topic, typ, t_ns, msg in drive_messages(images=False):
            if topic not in conns:
                conns[topic] = w.add_connection(topic, typ, typestore=ser.ts)
            if "header" in msg:
                msg = {**msg, "header": {**msg["header"], "seq": 0}}
            obj = ser.ts.deserialize_cdr(ser.cdr(typ, msg), typ)
            w.write(conns[topic], t_ns, ser.ts.serialize_ros1(obj, typ))


def huge_png(side: int = 13_000) -> bytes:
    """Return a real ``side`` x ``side`` 8-bit greyscale PNG of zeros (a few hundred KiB)."""

    def chunk(kind: bytes, body: bytes) -> bytes:
        crc = zlib.crc32(kind + body) & 0xFFFFFFFF
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", crc)

    comp = zlib.compressobj(9)
    row = bytes(side + 1)  # filter byte 0 and the row's pixels
    parts = [comp.compress(row) for _ in range(side)]
    parts.append(comp.flush())
    ihdr = struct.pack(">IIBBBBB", side, side, 8, 0, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", ihdr)
        + chunk(b"IDAT", b"".join(parts))
        + chunk(b"IEND", b"")
    )


def drive_with_huge_pictures(path: Path, side: int = 13_000) -> None:
    """Write the ROS 2 drive whose six camera pictures are ``side`` x ``side`` PNGs."""
    png = huge_png(side)

    def messages():  # type: ignore[no-untyped-def]
        for topic, typ, t_ns, msg in drive_messages():
            if typ == "sensor_msgs/msg/CompressedImage":
                msg = {**msg, "format": "png", "data": png}
            yield topic, typ, t_ns, msg

    write_mcap_ros2(path, messages())


def ros2_empty_sequence(path: Path, items: int = 8_000_000) -> None:
    """Write a ROS 2 MCAP whose own TFMessage schema is a sequence of an empty type.

    The one message declares ``items`` elements; each empty struct is one byte of CDR (the
    ``structure_needs_at_least_one_member`` byte ROS 2 adds), zeros that zstd packs into a
    couple of KiB. A decoder that trusts it builds ``items`` Python objects.
    """
    from mcap.writer import CompressionType, Writer

    schema = b"Nothing[] transforms\n" + b"=" * 80 + b"\nMSG: tf2_msgs/Nothing\n"
    data = b"\x00\x01\x00\x00" + struct.pack("<I", items) + bytes(items)
    with path.open("wb") as f:
        w = Writer(f, compression=CompressionType.ZSTD, chunk_size=64 * MiB)
        w.start("ros2", "forge")
        sid = w.register_schema("tf2_msgs/msg/TFMessage", "ros2msg", schema)
        cid = w.register_channel("/tf", "cdr", sid)
        w.add_message(cid, log_time=1_700_000_000 * 10**9, data=data, publish_time=0)
        w.finish()


def zip_with_huge_metadata(path: Path, size: int = 12 * MiB) -> None:
    """Write a zip of a rosbag2 folder whose ``metadata.yaml`` is ``size`` bytes of YAML."""
    rng = random.Random(0)
    head = "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: sqlite3\n"
    lines = [head, "  relative_file_paths:\n"]
    n = len(head)
    while n < size:
        line = f"    - bag_{rng.randrange(10**6):06d}_{'x' * 40}.db3\n"
        lines.append(line)
        n += len(line)
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("bag/metadata.yaml", "".join(lines))
        z.writestr("bag/bag_0.db3", b"SQLite format 3\x00")


def _mbtiles_base(path: Path) -> sqlite3.Connection:
    db = sqlite3.connect(path)
    db.execute("CREATE TABLE metadata (name TEXT, value TEXT)")
    db.executemany(
        "INSERT INTO metadata VALUES (?, ?)",
        [("name", "hostile"), ("format", "png"), ("minzoom", "0"), ("maxzoom", "1")],
    )
    return db


def mbtiles_recursive_view(path: Path) -> None:
    """Write MBTiles whose ``tiles`` is a VIEW over an endless recursive query."""
    db = _mbtiles_base(path)
    db.execute(
        "CREATE VIEW tiles AS WITH RECURSIVE r(zoom_level, tile_column, tile_row, tile_data)"
        " AS (SELECT 0, 0, 0, x'89504e47' UNION ALL"
        " SELECT zoom_level + 1, tile_column, tile_row, tile_data FROM r)"
        " SELECT * FROM r"
    )
    db.commit()
    db.close()


def mbtiles_metadata_bomb(path: Path, size: int = 64 * MiB, key: str = "attribution") -> None:
    """Write MBTiles with one tile and a ``size``-byte metadata value ``key`` (zeroblob)."""
    db = _mbtiles_base(path)
    db.execute("CREATE TABLE tiles (zoom_level, tile_column, tile_row, tile_data BLOB)")
    db.execute("INSERT INTO tiles VALUES (0, 0, 0, x'89504e470d0a1a0a')")
    db.execute("INSERT INTO metadata VALUES (?, zeroblob(?))", (key, size))
    db.commit()
    db.close()


def mbtiles_tile_bomb(path: Path, size: int = 64 * MiB) -> None:
    """Write MBTiles whose tile 0/0/0 is a ``size``-byte "png" (PNG magic, then zeros)."""
    db = _mbtiles_base(path)
    db.execute("CREATE TABLE tiles (zoom_level, tile_column, tile_row, tile_data BLOB)")
    db.execute("INSERT INTO tiles VALUES (0, 0, 0, ?)", (b"\x89PNG\r\n\x1a\n" + bytes(size),))
    db.commit()
    db.close()


def mbtiles_with_trigger(path: Path) -> None:
    """Write MBTiles with a proper tile table and a trigger on it."""
    db = _mbtiles_base(path)
    db.execute("CREATE TABLE tiles (zoom_level, tile_column, tile_row, tile_data BLOB)")
    db.execute("INSERT INTO tiles VALUES (0, 0, 0, x'89504e470d0a1a0a')")
    db.execute("CREATE TRIGGER t AFTER INSERT ON tiles BEGIN DELETE FROM metadata; END")
    db.commit()
    db.close()


def mbtiles_deduplicated(path: Path, tile: bytes) -> None:
    """Write MBTiles in mbutil's deduplicated layout: ``tiles`` a view over map and images."""
    db = _mbtiles_base(path)
    db.execute("CREATE TABLE map (zoom_level, tile_column, tile_row, tile_id TEXT)")
    db.execute("CREATE TABLE images (tile_data BLOB, tile_id TEXT)")
    db.execute(
        "CREATE VIEW tiles AS SELECT map.zoom_level AS zoom_level, map.tile_column AS"
        " tile_column, map.tile_row AS tile_row, images.tile_data AS tile_data FROM map"
        " JOIN images ON images.tile_id = map.tile_id"
    )
    db.execute("INSERT INTO images VALUES (?, 'a')", (tile,))
    db.executemany("INSERT INTO map VALUES (?, ?, ?, 'a')", [(0, 0, 0), (1, 0, 0), (1, 1, 1)])
    db.commit()
    db.close()


def _varint(n: int) -> bytes:
    out = bytearray()
    while True:
        b = n & 0x7F
        n >>= 7
        out.append(b | (0x80 if n else 0))
        if not n:
            return bytes(out)


def _pmtiles(
    path: Path,
    root_raw: bytes,
    *,
    metadata: bytes = b"{}",
    tile: bytes = b"\x89PNG\r\n\x1a\n",
    tile_compression: Compression = Compression.NONE,
) -> None:
    root = gzip.compress(root_raw, mtime=0)
    meta = gzip.compress(metadata, mtime=0)
    root_offset = 127
    meta_offset = root_offset + len(root)
    data_offset = meta_offset + len(meta)
    header = {
        "root_offset": root_offset,
        "root_length": len(root),
        "metadata_offset": meta_offset,
        "metadata_length": len(meta),
        "leaf_directory_offset": data_offset,
        "leaf_directory_length": 0,
        "tile_data_offset": data_offset,
        "tile_data_length": len(tile),
        "addressed_tiles_count": 1,
        "tile_entries_count": 1,
        "tile_contents_count": 1,
        "clustered": True,
        "internal_compression": Compression.GZIP,
        "tile_compression": tile_compression,
        "tile_type": TileType.PNG,
        "min_zoom": 0,
        "max_zoom": 0,
        "min_lon_e7": -180 * 10**7,
        "min_lat_e7": -85 * 10**7,
        "max_lon_e7": 180 * 10**7,
        "max_lat_e7": 85 * 10**7,
        "center_zoom": 0,
        "center_lon_e7": 0,
        "center_lat_e7": 0,
    }
    path.write_bytes(serialize_header(header) + root + meta + tile)


def _one_entry(length: int) -> bytes:
    # one entry: tile id 0, run length 1, the tile's length, offset 0 (+1: 0 means "follows")
    return _varint(1) + _varint(0) + _varint(1) + _varint(length) + _varint(1)


def pmtiles_directory_bomb(path: Path, entries: int = 4_000_000) -> None:
    """Write PMTiles whose root directory inflates to ``entries`` entries (16 MB) from ~16 KiB."""
    raw = _varint(entries) + b"\x01" * entries + b"\x01" * entries + b"\x08" * entries
    raw += b"\x01" + b"\x00" * (entries - 1)
    _pmtiles(path, raw)


def pmtiles_metadata_bomb(path: Path, size: int = 256 * MiB) -> None:
    """Write PMTiles whose gzip metadata inflates to ``size`` bytes of JSON string."""
    comp = zlib.compressobj(9, zlib.DEFLATED, 31)
    parts = [comp.compress(b'{"name": "')]
    chunk = b" " * MiB
    parts += [comp.compress(chunk) for _ in range(size // MiB)]
    parts += [comp.compress(b'"}'), comp.flush()]
    packed = b"".join(parts)
    _pmtiles_raw_meta(path, gzip.compress(_one_entry(8), mtime=0), packed, b"\x89PNG\r\n\x1a\n")


def _pmtiles_raw_meta(path: Path, root: bytes, meta: bytes, tile: bytes) -> None:
    """Write PMTiles with already-compressed root and metadata."""
    tmp = path.with_suffix(".tmp")
    _pmtiles(tmp, b"")
    header = bytearray(tmp.read_bytes()[:127])
    tmp.unlink()
    root_offset = 127
    meta_offset = root_offset + len(root)
    data_offset = meta_offset + len(meta)
    struct.pack_into(
        "<QQQQQQQQ",
        header,
        8,
        root_offset,
        len(root),
        meta_offset,
        len(meta),
        data_offset,
        0,
        data_offset,
        len(tile),
    )
    path.write_bytes(bytes(header) + root + meta + tile)


def pmtiles_tile_bomb(path: Path, size: int = 400 * MiB) -> None:
    """Write PMTiles whose one gzip tile inflates to a ``size``-byte "png"."""
    comp = zlib.compressobj(9, zlib.DEFLATED, 31)
    parts = [comp.compress(b"\x89PNG\r\n\x1a\n")]
    chunk = bytes(MiB)
    parts += [comp.compress(chunk) for _ in range(size // MiB)]
    parts.append(comp.flush())
    tile = b"".join(parts)
    _pmtiles(path, _one_entry(len(tile)), tile=tile, tile_compression=Compression.GZIP)
