"""The imagery packs the service knows: files given at start (``--tiles`` / ``WEED_TILES``) and
files uploaded in the UI, kept in ``<data>/tiles/``.

Uploaded packs are stored under a name made by the service (``<slug>.<mbtiles|pmtiles>``), so
no upload can name a path; given packs keep their own path and cannot be deleted through the API.
"""

from __future__ import annotations

import logging
import os
import threading
from pathlib import Path

from app.tilepacks import TilePack, TilePackError, open_pack, pack_name, sniff

log = logging.getLogger("weed.app")


def split_tiles_setting(value: str) -> list[Path]:
    """Split ``WEED_TILES`` at commas or the OS path separator into file paths."""
    parts: list[str] = []
    for chunk in value.split(","):
        parts.extend(chunk.split(os.pathsep))
    return [Path(p.strip()).expanduser() for p in parts if p.strip()]


class TileRegistry:
    """Opened packs by name; thread-safe for the upload and delete routes."""

    def __init__(self, upload_dir: Path) -> None:
        self.upload_dir = upload_dir
        self._packs: dict[str, TilePack] = {}
        self._lock = threading.Lock()

    def load_given(self, files: list[Path]) -> None:
        """Open the packs given at start; raise :class:`TilePackError` on the first bad one."""
        for path in files:
            pack = open_pack(path.resolve(), self._free_name(pack_name(path.stem)), uploaded=False)
            self._packs[pack.info.name] = pack

    def load_uploaded(self) -> None:
        """Open the packs uploaded earlier; a file that no longer opens is logged and skipped."""
        if not self.upload_dir.is_dir():
            return
        for path in sorted(self.upload_dir.iterdir()):
            if path.suffix not in (".mbtiles", ".pmtiles") or not path.is_file():
                continue
            try:
                pack = open_pack(path, self._free_name(path.stem), uploaded=True)
            except TilePackError as exc:
                log.warning("skipping stored imagery pack: %s", exc)
                continue
            self._packs[pack.info.name] = pack

    def get(self, name: str) -> TilePack | None:
        """The pack called ``name``, if any."""
        return self._packs.get(name)

    def all(self) -> list[TilePack]:
        """Every pack, given ones first, then uploads, each in name order."""
        return sorted(self._packs.values(), key=lambda p: (p.info.uploaded, p.info.name))

    def add_upload(self, received: Path, filename: str) -> TilePack:
        """Check a received file and keep it as a new pack; the file is moved or removed."""
        label = Path(filename).name or "upload"
        try:
            kind = sniff(received)
        except TilePackError:
            received.unlink(missing_ok=True)
            raise TilePackError(label, "neither an MBTiles (SQLite) nor a PMTiles file") from None
        with self._lock:
            name = self._free_name(pack_name(Path(label).stem))
            self.upload_dir.mkdir(parents=True, exist_ok=True)
            target = self.upload_dir / f"{name}.{kind}"
            try:
                # Checked where it was received: a refused file never reaches the packs folder.
                open_pack(received, name, uploaded=True, label=label).close()
            except TilePackError:
                received.unlink(missing_ok=True)
                raise
            received.replace(target)
            pack = open_pack(target, name, uploaded=True, label=label)
            self._packs[name] = pack
        return pack

    def delete(self, name: str) -> bool:
        """Forget and remove an uploaded pack; False if there is no such uploaded pack."""
        with self._lock:
            pack = self._packs.get(name)
            if pack is None or not pack.info.uploaded:
                return False
            del self._packs[name]
        pack.close()
        pack.path.unlink(missing_ok=True)
        return True

    def close(self) -> None:
        """Close every pack."""
        for pack in self._packs.values():
            pack.close()
        self._packs.clear()

    def _free_name(self, base: str) -> str:
        name, n = base, 2
        while name in self._packs:
            name = f"{base}-{n}"
            n += 1
        return name
