"""Offline imagery packs: read raster tiles from MBTiles (SQLite) and PMTiles files.

A pack is opened once and checked then (file type, tile type, metadata), so a hostile or
wrong file is refused with a message naming the file and what is wrong, before anything is
served from it. Tiles are then read by ``(z, x, y)`` in the XYZ scheme the map uses; MBTiles
stores rows in the TMS scheme (row 0 at the south), so its row is flipped.
"""

from __future__ import annotations

import gzip
import mmap
import re
import sqlite3
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pmtiles.reader import Reader
from pmtiles.tile import Compression, TileType, deserialize_directory, deserialize_header

SQLITE_MAGIC = b"SQLite format 3\x00"
PMTILES_MAGIC = b"PMTiles"
# The raster tile types a Leaflet tile layer can draw, by file extension.
CONTENT_TYPES = {"png": "image/png", "jpg": "image/jpeg", "webp": "image/webp"}
_MBTILES_FORMATS = {"png": "png", "jpg": "jpg", "jpeg": "jpg", "webp": "webp"}
_PMTILES_TYPES = {TileType.PNG: "png", TileType.JPEG: "jpg", TileType.WEBP: "webp"}
_VECTOR = "vector tiles (pbf/MVT) are not supported yet: give a raster pack (png, jpg, webp)"


class TilePackError(ValueError):
    """A file that is not a usable imagery pack; the message names the file and the fault."""

    def __init__(self, file: str, message: str) -> None:
        super().__init__(f"{file}: {message}")
        self.file = file
        self.reason = message


@dataclass(frozen=True)
class PackInfo:
    """What the UI is told about a pack (never its path on the server)."""

    name: str
    format: str  # "mbtiles" or "pmtiles"
    tile_type: str  # file extension of its tiles: png, jpg, webp
    bounds: tuple[float, float, float, float] | None  # west, south, east, north, degrees
    min_zoom: int
    max_zoom: int
    attribution: str
    title: str
    uploaded: bool

    def as_json(self) -> dict[str, Any]:
        """The pack as the API lists it, with its tile URL template."""
        return {
            "name": self.name,
            "title": self.title,
            "format": self.format,
            "tile_type": self.tile_type,
            "content_type": CONTENT_TYPES[self.tile_type],
            "bounds": list(self.bounds) if self.bounds else None,
            "min_zoom": self.min_zoom,
            "max_zoom": self.max_zoom,
            "attribution": self.attribution,
            "uploaded": self.uploaded,
            "url": f"/tiles/{self.name}/{{z}}/{{x}}/{{y}}.{self.tile_type}",
        }


def pack_name(stem: str) -> str:
    """Make a URL-safe pack name from a file name's stem (``My Farm 2024`` -> ``my-farm-2024``)."""
    name = re.sub(r"[^a-z0-9_-]+", "-", stem.lower()).strip("-_")
    return name[:60] or "pack"


def sniff(path: Path) -> str:
    """Say whether ``path`` is an MBTiles or a PMTiles file by its first bytes."""
    with path.open("rb") as f:
        head = f.read(16)
    if head == SQLITE_MAGIC:
        return "mbtiles"
    if head.startswith(PMTILES_MAGIC):
        return "pmtiles"
    raise TilePackError(path.name, "neither an MBTiles (SQLite) nor a PMTiles file")


def open_pack(path: Path, name: str, *, uploaded: bool, label: str | None = None) -> TilePack:
    """Open and check a pack file; raise :class:`TilePackError` saying what is wrong."""
    label = label or path.name
    if not path.is_file():
        raise TilePackError(label, "no such file")
    kind = sniff(path)
    if kind == "mbtiles":
        return MBTilesPack(path, name, uploaded=uploaded, label=label)
    return PMTilesPack(path, name, uploaded=uploaded, label=label)


class TilePack:
    """One opened pack: its description and a way to read a tile."""

    info: PackInfo
    path: Path

    def tile(self, z: int, x: int, y: int) -> bytes | None:
        """The tile at XYZ ``(z, x, y)``, or None where the pack has none."""
        raise NotImplementedError

    def close(self) -> None:
        """Release the file."""


def _bounds(values: list[float], label: str) -> tuple[float, float, float, float]:
    w, s, e, n = values
    if not (-180 <= w <= 180 and -180 <= e <= 180 and -90 <= s <= n <= 90):
        raise TilePackError(label, f"bounds {values} are not west,south,east,north in degrees")
    return (w, s, e, n)


class MBTilesPack(TilePack):
    """An MBTiles 1.x file: a SQLite ``metadata`` table and a ``tiles`` table (TMS rows)."""

    def __init__(self, path: Path, name: str, *, uploaded: bool, label: str) -> None:
        self.path = path
        # Read-only: a pack is never written, and a hostile file cannot make us write.
        self._db = sqlite3.connect(f"file:{path}?mode=ro", uri=True, check_same_thread=False)
        self._lock = threading.Lock()
        try:
            self.info = self._describe(name, uploaded, label)
        except sqlite3.DatabaseError as exc:
            self._db.close()
            raise TilePackError(label, f"not a readable MBTiles database ({exc})") from None
        except TilePackError:
            self._db.close()
            raise

    def _describe(self, name: str, uploaded: bool, label: str) -> PackInfo:
        tables = {r[0] for r in self._db.execute("SELECT name FROM sqlite_master")}
        missing = {"metadata", "tiles"} - tables
        if missing:
            raise TilePackError(label, f"an MBTiles file needs the tables {sorted(missing)}")
        meta = {str(k): str(v) for k, v in self._db.execute("SELECT name, value FROM metadata")}
        fmt = meta.get("format", "").lower()
        if fmt in ("pbf", "mvt"):
            raise TilePackError(label, _VECTOR)
        if not fmt:
            row = self._db.execute("SELECT tile_data FROM tiles LIMIT 1").fetchone()
            fmt = _sniff_image(bytes(row[0])) if row else ""
        if fmt not in _MBTILES_FORMATS:
            raise TilePackError(label, f"tile format {fmt!r} is not png, jpg or webp")
        zooms = self._db.execute("SELECT min(zoom_level), max(zoom_level) FROM tiles").fetchone()
        if zooms[0] is None:
            raise TilePackError(label, "the pack holds no tiles")
        bounds = None
        if "bounds" in meta:
            try:
                bounds = _bounds([float(v) for v in meta["bounds"].split(",")], label)
            except ValueError:
                raise TilePackError(
                    label, f"metadata bounds {meta['bounds']!r} unreadable"
                ) from None
        return PackInfo(
            name=name,
            format="mbtiles",
            tile_type=_MBTILES_FORMATS[fmt],
            bounds=bounds,
            min_zoom=int(meta.get("minzoom", zooms[0])),
            max_zoom=int(meta.get("maxzoom", zooms[1])),
            attribution=meta.get("attribution", ""),
            title=meta.get("name", name),
            uploaded=uploaded,
        )

    def tile(self, z: int, x: int, y: int) -> bytes | None:
        """Read one tile; MBTiles counts rows from the south (TMS), the map from the north."""
        if not 0 <= z <= 30:
            return None
        tms_row = (1 << z) - 1 - y
        with self._lock:
            row = self._db.execute(
                "SELECT tile_data FROM tiles WHERE zoom_level=? AND tile_column=? AND tile_row=?",
                (z, x, tms_row),
            ).fetchone()
        return bytes(row[0]) if row and row[0] is not None else None

    def close(self) -> None:
        """Close the database."""
        self._db.close()


class PMTilesPack(TilePack):
    """A PMTiles v3 archive, memory-mapped and read with the ``pmtiles`` package."""

    def __init__(self, path: Path, name: str, *, uploaded: bool, label: str) -> None:
        self.path = path
        self._file = path.open("rb")
        try:
            self._map = mmap.mmap(self._file.fileno(), 0, access=mmap.ACCESS_READ)
        except ValueError:
            self._file.close()
            raise TilePackError(label, "the file is empty") from None
        self._reader = Reader(self._get)  # type: ignore[no-untyped-call]
        try:
            self.info, self._tile_gzip = self._describe(name, uploaded, label)
        except TilePackError:
            self.close()
            raise
        except Exception as exc:  # the pmtiles reader raises whatever a bad byte leads to
            self.close()
            raise TilePackError(label, f"not a readable PMTiles v3 archive ({exc!r})") from None

    def _get(self, offset: int, length: int) -> bytes:
        if offset < 0 or length < 0 or offset + length > len(self._map):
            raise ValueError(f"range {offset}+{length} outside the file")
        return self._map[offset : offset + length]

    def _describe(self, name: str, uploaded: bool, label: str) -> tuple[PackInfo, bool]:
        if len(self._map) < 127:
            raise TilePackError(label, "the file is shorter than a PMTiles header")
        header = deserialize_header(self._get(0, 127))
        kind = header["tile_type"]
        if kind == TileType.MVT:
            raise TilePackError(label, _VECTOR)
        if kind not in _PMTILES_TYPES:
            raise TilePackError(label, f"tile type {kind.name} is not png, jpg or webp")
        if header["tile_compression"] not in (Compression.NONE, Compression.GZIP):
            raise TilePackError(label, f"tile compression {header['tile_compression'].name}")
        # Reading the root directory now finds a truncated or garbled archive before serving.
        deserialize_directory(self._get(header["root_offset"], header["root_length"]))
        meta = self._reader.metadata() if header["metadata_length"] else {}  # type: ignore[no-untyped-call]
        if not isinstance(meta, dict):
            raise TilePackError(label, "its metadata is not a JSON object")
        e7 = 10_000_000
        bounds = _bounds(
            [
                header["min_lon_e7"] / e7,
                header["min_lat_e7"] / e7,
                header["max_lon_e7"] / e7,
                header["max_lat_e7"] / e7,
            ],
            label,
        )
        info = PackInfo(
            name=name,
            format="pmtiles",
            tile_type=_PMTILES_TYPES[kind],
            bounds=bounds,
            min_zoom=header["min_zoom"],
            max_zoom=header["max_zoom"],
            attribution=str(meta.get("attribution", "")),
            title=str(meta.get("name", name)),
            uploaded=uploaded,
        )
        return info, header["tile_compression"] == Compression.GZIP

    def tile(self, z: int, x: int, y: int) -> bytes | None:
        """Read one tile (the archive counts rows from the north, as the map does)."""
        if not (0 <= z <= 26 and 0 <= x < (1 << z) and 0 <= y < (1 << z)):
            return None
        try:
            data = self._reader.get(z, x, y)  # type: ignore[no-untyped-call]
        except Exception:  # a garbled leaf directory: treat as no tile rather than a 500
            return None
        if data is None:
            return None
        return gzip.decompress(data) if self._tile_gzip else bytes(data)

    def close(self) -> None:
        """Unmap and close the file."""
        if hasattr(self, "_map"):
            self._map.close()
        self._file.close()


def _sniff_image(data: bytes) -> str:
    if data.startswith(b"\x89PNG"):
        return "png"
    if data.startswith(b"\xff\xd8"):
        return "jpg"
    if data[:4] == b"RIFF" and data[8:12] == b"WEBP":
        return "webp"
    return "unknown"
