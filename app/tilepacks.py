"""Offline imagery packs: read raster tiles from MBTiles (SQLite) and PMTiles files.

A pack is checked once (file type, tile type, metadata, its schema or directory), so a
hostile or wrong file is refused with a message naming the file and what is wrong, before
anything is served from it; an uploaded pack is checked in an import worker and the verdict
(:meth:`PackInfo.to_record`) is kept beside it, so a start does not check it again. Reading is
bounded (:mod:`app.tilebounds`): :mod:`app.tilepack_mbtiles` and :mod:`app.tilepack_pmtiles`.
Tiles are read by ``(z, x, y)`` in the XYZ scheme the map uses; MBTiles stores rows in the
TMS scheme (row 0 at the south), so its row is flipped.
"""

from __future__ import annotations

import re
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from pmtiles.tile import TileType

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

    def __reduce__(self) -> tuple[Any, ...]:
        # Raised in an import worker (app.importpool) and re-raised in the server.
        return (TilePackError, (self.file, self.reason))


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

    def to_record(self) -> dict[str, Any]:
        """The description as plain JSON, as the verdict file keeps it."""
        return asdict(self)

    @classmethod
    def from_record(cls, record: dict[str, Any]) -> PackInfo:
        """The description from :meth:`to_record`'s output."""
        rec = dict(record)
        rec["bounds"] = tuple(rec["bounds"]) if rec.get("bounds") else None
        return cls(**rec)


def pack_name(stem: str) -> str:
    """Make a URL-safe pack name from a file name's stem (``My Farm 2024`` -> ``my-farm-2024``)."""
    name = re.sub(r"[^a-z0-9_-]+", "-", stem.lower()).strip("-_")
    return name[:60] or "pack"


def sniff(path: Path, label: str | None = None) -> str:
    """Say whether ``path`` is an MBTiles or a PMTiles file by its first bytes."""
    with path.open("rb") as f:
        head = f.read(16)
    if head == SQLITE_MAGIC:
        return "mbtiles"
    if head.startswith(PMTILES_MAGIC):
        return "pmtiles"
    raise TilePackError(label or path.name, "neither an MBTiles (SQLite) nor a PMTiles file")


def open_pack(
    path: Path,
    name: str,
    *,
    uploaded: bool,
    label: str | None = None,
    info: PackInfo | None = None,
) -> TilePack:
    """Open and check a pack file; raise :class:`TilePackError` saying what is wrong.

    With ``info`` (the verdict of an earlier check of this very file) the check is skipped.
    """
    from app.tilepack_mbtiles import MBTilesPack
    from app.tilepack_pmtiles import PMTilesPack

    label = label or path.name
    if not path.is_file():
        raise TilePackError(label, "no such file")
    kind = sniff(path, label)
    if kind == "mbtiles":
        return MBTilesPack(path, name, uploaded=uploaded, label=label, info=info)
    return PMTilesPack(path, name, uploaded=uploaded, label=label, info=info)


def check_pack(path: Path, name: str, label: str) -> PackInfo:
    """Check an uploaded pack file and return its description (run in an import worker)."""
    pack = open_pack(path, name, uploaded=True, label=label)
    pack.close()
    return pack.info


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


def _sniff_image(data: bytes) -> str:
    if data.startswith(b"\x89PNG"):
        return "png"
    if data.startswith(b"\xff\xd8"):
        return "jpg"
    if data[:4] == b"RIFF" and data[8:12] == b"WEBP":
        return "webp"
    return "unknown"
