"""Make small imagery packs for the tests: real PNG tiles (Pillow) in MBTiles and PMTiles.

MBTiles is written with sqlite3 to the MBTiles 1.3 layout (TMS rows), PMTiles with the
``pmtiles`` package's own writer.
"""

from __future__ import annotations

import io
import math
import sqlite3
from pathlib import Path

from PIL import Image
from pmtiles.tile import Compression, TileType, zxy_to_tileid
from pmtiles.writer import Writer

# Copehill Down, where the example missions are.
LAT, LON = 51.18, -2.03


def tile_xy(lat: float, lon: float, z: int) -> tuple[int, int]:
    """The XYZ tile holding (lat, lon) at zoom z."""
    n = 1 << z
    x = int((lon + 180.0) / 360.0 * n)
    lat_r = math.radians(lat)
    y = int((1.0 - math.asinh(math.tan(lat_r)) / math.pi) / 2.0 * n)
    return x, y


def png_tile(colour: tuple[int, int, int], size: int = 256) -> bytes:
    """A real PNG of one colour."""
    buf = io.BytesIO()
    Image.new("RGB", (size, size), colour).save(buf, format="PNG")
    return buf.getvalue()


def _shade(colour: tuple[int, int, int], dx: int, dy: int) -> tuple[int, int, int]:
    """The colour nudged by a tile's offset, so that every tile of a zoom differs."""
    return (colour[0], (colour[1] + 12 * (dx + 2)) % 256, (colour[2] + 12 * (dy + 2)) % 256)


def tiles_around(
    lat: float = LAT, lon: float = LON, zooms: range = range(15, 19), radius: int = 2
) -> dict[tuple[int, int, int], tuple[int, int]]:
    """XYZ keys of a (2 radius + 1)^2 block of tiles per zoom around a point."""
    out: dict[tuple[int, int, int], tuple[int, int]] = {}
    for z in zooms:
        cx, cy = tile_xy(lat, lon, z)
        for dx in range(-radius, radius + 1):
            for dy in range(-radius, radius + 1):
                out[(z, cx + dx, cy + dy)] = (dx, dy)
    return out


def make_mbtiles(
    path: Path, colour: tuple[int, int, int], *, name: str = "farm", fmt: str = "png"
) -> dict[tuple[int, int, int], bytes]:
    """Write an MBTiles pack of tiles around the site (each a shade apart); return its tiles."""
    keys = tiles_around()
    tiles = {key: png_tile(_shade(colour, *off)) for key, off in keys.items()}
    db = sqlite3.connect(path)
    db.execute("CREATE TABLE metadata (name TEXT, value TEXT)")
    db.execute(
        "CREATE TABLE tiles (zoom_level INTEGER, tile_column INTEGER, tile_row INTEGER,"
        " tile_data BLOB)"
    )
    meta = {
        "name": name,
        "format": fmt,
        "bounds": f"{LON - 0.05},{LAT - 0.03},{LON + 0.05},{LAT + 0.03}",
        "minzoom": "15",
        "maxzoom": "18",
        "attribution": f"{name} imagery (test)",
    }
    db.executemany("INSERT INTO metadata VALUES (?, ?)", meta.items())
    for (z, x, y), data in tiles.items():
        # MBTiles rows count from the south (TMS).
        db.execute("INSERT INTO tiles VALUES (?, ?, ?, ?)", (z, x, (1 << z) - 1 - y, data))
    db.commit()
    db.close()
    return tiles


def make_pmtiles(
    path: Path,
    colour: tuple[int, int, int],
    *,
    name: str = "survey",
    tile_type: TileType = TileType.PNG,
) -> dict[tuple[int, int, int], bytes]:
    """Write a PMTiles pack with the pmtiles writer; return its XYZ tiles."""
    keys = tiles_around()
    tiles = {key: png_tile(_shade(colour, *off)) for key, off in keys.items()}
    e7 = 10_000_000
    with path.open("wb") as f:
        writer = Writer(f)
        for key in sorted(tiles, key=lambda k: zxy_to_tileid(*k)):
            writer.write_tile(zxy_to_tileid(*key), tiles[key])
        writer.finalize(
            {
                "tile_type": tile_type,
                "tile_compression": Compression.NONE,
                "min_zoom": 15,
                "max_zoom": 18,
                "min_lon_e7": int((LON - 0.05) * e7),
                "min_lat_e7": int((LAT - 0.03) * e7),
                "max_lon_e7": int((LON + 0.05) * e7),
                "max_lat_e7": int((LAT + 0.03) * e7),
                "center_zoom": 17,
                "center_lon_e7": int(LON * e7),
                "center_lat_e7": int(LAT * e7),
            },
            {"name": name, "attribution": f"{name} imagery (test)"},
        )
    return tiles
