"""MBTiles packs (SQLite) read under deadlines; views, triggers and oversized values refused."""

from __future__ import annotations

import re
import sqlite3
import threading
from pathlib import Path
from typing import Any

from app.tilebounds import (
    CHECK_DEADLINE_S,
    MAX_METADATA_BYTES,
    MAX_TILE_BYTES,
    TILE_DEADLINE_S,
    Deadline,
    TooLargeError,
)
from app.tilepacks import (
    _MBTILES_FORMATS,
    _VECTOR,
    PackInfo,
    TilePack,
    TilePackError,
    _bounds,
    _sniff_image,
)

_META_KEYS = ("name", "format", "bounds", "minzoom", "maxzoom", "attribution")
# The deduplicating layout of mbutil and TileMill: ``tiles`` a view joining ``map`` and
# ``images``. Any other view (a recursive one never ends) or a trigger is refused.
_DEDUP_VIEW = re.compile(
    r"create view (if not exists )?[\"'`\[]?tiles[\"'`\]]? as select [\w.,\s]+ from map"
    r" (left |inner )?join images on [\w.=\s]+;?"
)


class MBTilesPack(TilePack):
    """An MBTiles 1.x file: a SQLite ``metadata`` table and a ``tiles`` table (TMS rows).

    Every statement runs under a deadline (:class:`~app.tilebounds.Deadline`); ``info`` from
    an earlier check (the verdict kept at upload) skips the check.
    """

    def __init__(
        self, path: Path, name: str, *, uploaded: bool, label: str, info: PackInfo | None = None
    ) -> None:
        self.path = path
        # Read-only: a pack is never written, and a hostile file cannot make us write.
        self._db = sqlite3.connect(f"file:{path}?mode=ro", uri=True, check_same_thread=False)
        self._deadline = Deadline(self._db)
        self._lock = threading.Lock()
        try:
            self.info = info or self._describe(name, uploaded, label)
        except sqlite3.DatabaseError as exc:
            self._db.close()
            raise TilePackError(label, f"not a readable MBTiles database ({exc})") from None
        except TimeoutError as exc:
            self._db.close()
            raise TilePackError(label, f"checking it took too long: {exc}") from None
        except TilePackError:
            self._db.close()
            raise

    def _query(self, seconds: float, sql: str, args: tuple[Any, ...] = ()) -> list[Any]:
        rows: list[Any] = self._deadline.run(  # type: ignore[assignment]
            seconds, lambda: self._db.execute(sql, args).fetchall()
        )
        return rows

    def _check_schema(self, label: str) -> None:
        objects = self._query(
            CHECK_DEADLINE_S, "SELECT type, name, sql FROM sqlite_master LIMIT 10000"
        )
        kinds = {str(n): (str(t), str(sql or "")) for t, n, sql in objects}
        if any(t == "trigger" for t, _n, _s in objects):
            raise TilePackError(label, "an MBTiles file must not hold triggers")
        missing = {"metadata", "tiles"} - set(kinds)
        if missing:
            raise TilePackError(label, f"an MBTiles file needs the tables {sorted(missing)}")
        if kinds["metadata"][0] != "table":
            raise TilePackError(label, "its metadata is a view, not a table")
        kind, sql = kinds["tiles"]
        if kind == "view":
            plain = " ".join(sql.lower().split())
            tables_ok = all(kinds.get(t, ("",))[0] == "table" for t in ("map", "images"))
            if not (_DEDUP_VIEW.fullmatch(plain) and tables_ok):
                raise TilePackError(
                    label,
                    "its tiles are a view other than the map/images join of deduplicated "
                    "MBTiles; views are refused (one could make every read endless)",
                )
        elif kind != "table":
            raise TilePackError(label, f"its tiles are a {kind}, not a table")

    def _describe(self, name: str, uploaded: bool, label: str) -> PackInfo:
        self._check_schema(label)
        rows = self._query(
            CHECK_DEADLINE_S,
            # length() of a BLOB is read from the record header; the value is loaded only
            # when it is small. (A TEXT value is read to count its characters: SQLite 3.40
            # has no octet_length; the import worker's memory cap and deadline bound that.)
            "SELECT name, CASE WHEN length(value) <= ? THEN value END, length(value)"
            f" FROM metadata WHERE name IN ({','.join('?' * len(_META_KEYS))}) LIMIT 100",
            (MAX_METADATA_BYTES, *_META_KEYS),
        )
        meta: dict[str, str] = {}
        for key, value, size in rows:
            if size is not None and int(size) > MAX_METADATA_BYTES:
                raise TilePackError(
                    label,
                    f"metadata {key!r} is {size} bytes, over the limit of {MAX_METADATA_BYTES}",
                )
            meta[str(key)] = (
                value.decode("utf-8", "replace") if isinstance(value, bytes) else str(value)
            )
        fmt = meta.get("format", "").lower()
        if fmt in ("pbf", "mvt"):
            raise TilePackError(label, _VECTOR)
        if not fmt:
            row = self._query(
                CHECK_DEADLINE_S,
                "SELECT substr(tile_data, 1, 16) FROM tiles WHERE tile_data IS NOT NULL LIMIT 1",
            )
            fmt = _sniff_image(bytes(row[0][0])) if row else ""
        if fmt not in _MBTILES_FORMATS:
            raise TilePackError(label, f"tile format {fmt!r} is not png, jpg or webp")
        if not self._query(CHECK_DEADLINE_S, "SELECT 1 FROM tiles LIMIT 1"):
            raise TilePackError(label, "the pack holds no tiles")
        if "minzoom" in meta and "maxzoom" in meta:
            zooms = (meta["minzoom"], meta["maxzoom"])
        else:  # a scan of the zoom column: bounded by the deadline
            zooms = self._query(
                CHECK_DEADLINE_S, "SELECT min(zoom_level), max(zoom_level) FROM tiles"
            )[0]
        bounds = None
        if "bounds" in meta:
            try:
                bounds = _bounds([float(v) for v in meta["bounds"].split(",")], label)
            except ValueError:
                raise TilePackError(
                    label, f"metadata bounds {meta['bounds'][:80]!r} unreadable"
                ) from None
        try:
            min_zoom, max_zoom = int(zooms[0]), int(zooms[1])
        except (TypeError, ValueError):
            raise TilePackError(label, f"zoom levels {zooms!r} are not whole numbers") from None
        return PackInfo(
            name=name,
            format="mbtiles",
            tile_type=_MBTILES_FORMATS[fmt],
            bounds=bounds,
            min_zoom=min_zoom,
            max_zoom=max_zoom,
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
            try:
                rows = self._query(
                    TILE_DEADLINE_S,
                    "SELECT length(tile_data), CASE WHEN length(tile_data) <= ? THEN tile_data"
                    " END FROM tiles WHERE zoom_level=? AND tile_column=? AND tile_row=?"
                    " LIMIT 1",
                    (MAX_TILE_BYTES, z, x, tms_row),
                )
            except (TimeoutError, sqlite3.DatabaseError):
                return None  # a damaged page or a slow view: no tile rather than a 500
        if not rows or rows[0][0] is None:
            return None
        if rows[0][1] is None:
            raise TooLargeError(
                f"tile {z}/{x}/{y} is {rows[0][0]} bytes, over the limit of {MAX_TILE_BYTES}"
            )
        return bytes(rows[0][1])

    def close(self) -> None:
        """Close the database."""
        self._db.close()
