"""PMTiles v3 packs, memory-mapped, with directories, metadata and tiles inflated under caps."""

from __future__ import annotations

import json
import mmap
import threading
from collections import OrderedDict
from pathlib import Path
from typing import Any

from pmtiles.tile import Compression, Entry, TileType, deserialize_header, find_tile, zxy_to_tileid

from app.tilebounds import (
    MAX_DIRECTORY_BYTES,
    MAX_METADATA_BYTES,
    MAX_ROOT_BYTES,
    MAX_TILE_BYTES,
    TooLargeError,
    directory,
    inflate,
)
from app.tilepacks import _PMTILES_TYPES, _VECTOR, PackInfo, TilePack, TilePackError, _bounds


class PMTilesPack(TilePack):
    """A PMTiles v3 archive, memory-mapped; directories and tiles inflated under the caps.

    The root directory is read once (at the check) and kept; leaf directories are kept in a
    small cache, so a tile request reads the tile and at most one leaf.
    """

    LEAVES_KEPT = 64
    TOO_LARGE_KEPT = 4096  # tile ids known to pass the cap

    def __init__(
        self,
        path: Path,
        name: str,
        *,
        uploaded: bool,
        label: str,
        info: PackInfo | None = None,
    ) -> None:
        self.path = path
        self._label = label
        self._file = path.open("rb")
        try:
            self._map = mmap.mmap(self._file.fileno(), 0, access=mmap.ACCESS_READ)
        except ValueError:
            self._file.close()
            raise TilePackError(label, "the file is empty") from None
        self._leaves: OrderedDict[tuple[int, int], list[Entry]] = OrderedDict()
        self._too_large: set[int] = set()
        self._lock = threading.Lock()
        try:
            self._header = self._read_header(label)
            self._root = self._directory(
                self._header["root_offset"], self._header["root_length"], "its root directory"
            )
            self.info = info or self._describe(name, uploaded, label)
        except TilePackError:
            self.close()
            raise
        except TooLargeError as exc:
            self.close()
            raise TilePackError(label, str(exc)) from None
        except Exception as exc:  # a bad byte leads anywhere in the header parser
            self.close()
            raise TilePackError(label, f"not a readable PMTiles v3 archive ({exc!r})") from None
        self._tile_gzip = self._header["tile_compression"] == Compression.GZIP

    def _get(self, offset: int, length: int) -> bytes:
        if offset < 0 or length < 0 or offset + length > len(self._map):
            raise ValueError(f"range {offset}+{length} outside the file")
        return self._map[offset : offset + length]

    def _read_header(self, label: str) -> dict[str, Any]:
        if len(self._map) < 127:
            raise TilePackError(label, "the file is shorter than a PMTiles header")
        header: dict[str, Any] = dict(deserialize_header(self._get(0, 127)))
        kind = header["tile_type"]
        if kind == TileType.MVT:
            raise TilePackError(label, _VECTOR)
        if kind not in _PMTILES_TYPES:
            raise TilePackError(label, f"tile type {kind.name} is not png, jpg or webp")
        if header["tile_compression"] not in (Compression.NONE, Compression.GZIP):
            raise TilePackError(label, f"tile compression {header['tile_compression'].name}")
        if header["internal_compression"] not in (Compression.NONE, Compression.GZIP):
            raise TilePackError(
                label, f"directory compression {header['internal_compression'].name}"
            )
        if header["root_length"] > MAX_ROOT_BYTES:
            raise TilePackError(
                label,
                f"its root directory is {header['root_length']} bytes; PMTiles v3 keeps it "
                f"within the first 16 KiB ({MAX_ROOT_BYTES} bytes)",
            )
        return header

    def _inflate(self, data: bytes, limit: int, what: str) -> bytes:
        if self._header["internal_compression"] == Compression.NONE:
            if len(data) > limit:
                raise TooLargeError(f"{what} is {len(data)} bytes, over the limit of {limit}")
            return data
        return inflate(data, limit, what)

    def _directory(self, offset: int, length: int, what: str) -> list[Entry]:
        if length > MAX_DIRECTORY_BYTES:
            raise TooLargeError(f"{what} is {length} bytes, over the limit")
        raw = self._inflate(self._get(offset, length), MAX_DIRECTORY_BYTES, what)
        return directory(raw, what)

    def _describe(self, name: str, uploaded: bool, label: str) -> PackInfo:
        header = self._header
        meta: Any = {}
        if header["metadata_length"]:
            if header["metadata_length"] > MAX_METADATA_BYTES:
                raise TooLargeError(
                    f"its metadata is {header['metadata_length']} bytes, over the limit of "
                    f"{MAX_METADATA_BYTES}"
                )
            raw = self._get(header["metadata_offset"], header["metadata_length"])
            meta = json.loads(self._inflate(raw, MAX_METADATA_BYTES, "its metadata"))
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
        return PackInfo(
            name=name,
            format="pmtiles",
            tile_type=_PMTILES_TYPES[header["tile_type"]],
            bounds=bounds,
            min_zoom=header["min_zoom"],
            max_zoom=header["max_zoom"],
            attribution=str(meta.get("attribution", ""))[:4096],
            title=str(meta.get("name", name))[:200],
            uploaded=uploaded,
        )

    def _leaf(self, offset: int, length: int) -> list[Entry]:
        key = (offset, length)
        with self._lock:
            hit = self._leaves.get(key)
            if hit is not None:
                self._leaves.move_to_end(key)
                return hit
        entries = self._directory(offset, length, "a leaf directory")
        with self._lock:
            self._leaves[key] = entries
            while len(self._leaves) > self.LEAVES_KEPT:
                self._leaves.popitem(last=False)
        return entries

    def tile(self, z: int, x: int, y: int) -> bytes | None:
        """Read one tile (the archive counts rows from the north, as the map does).

        A tile found too large is remembered, so asking again does not inflate it again.
        """
        if not (0 <= z <= 26 and 0 <= x < (1 << z) and 0 <= y < (1 << z)):
            return None
        tile_id = zxy_to_tileid(z, x, y)
        if tile_id in self._too_large:
            raise TooLargeError(f"tile {z}/{x}/{y} inflates past {MAX_TILE_BYTES} bytes")
        try:
            return self._tile(z, x, y, tile_id)
        except TooLargeError:
            if len(self._too_large) < self.TOO_LARGE_KEPT:
                self._too_large.add(tile_id)
            raise

    def _tile(self, z: int, x: int, y: int, tile_id: int) -> bytes | None:
        entries, h = self._root, self._header
        for _depth in range(4):  # the spec's deepest directory tree
            found = find_tile(entries, tile_id)
            if found is None:
                return None
            if found.run_length:
                if found.length > MAX_TILE_BYTES:
                    raise TooLargeError(
                        f"tile {z}/{x}/{y} is {found.length} bytes, over the limit of "
                        f"{MAX_TILE_BYTES}"
                    )
                try:
                    data = self._get(h["tile_data_offset"] + found.offset, found.length)
                except ValueError:
                    return None  # the entry points outside the file
                if not self._tile_gzip:
                    return data
                try:
                    return inflate(data, MAX_TILE_BYTES, f"tile {z}/{x}/{y}")
                except TooLargeError:
                    raise
                except ValueError:
                    return None
            try:
                entries = self._leaf(h["leaf_directory_offset"] + found.offset, found.length)
            except TooLargeError:
                raise
            except ValueError:
                return None  # a garbled leaf directory: treat as no tile rather than a 500
        return None

    def close(self) -> None:
        """Unmap and close the file."""
        if hasattr(self, "_map"):
            self._map.close()
        self._file.close()
