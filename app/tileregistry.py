"""The imagery packs the service knows: files given at start (``--tiles`` / ``WEED_TILES``) and
files uploaded in the UI, kept in ``<data>/tiles/``.

Uploaded packs are stored under a name made by the service (``<slug>.<mbtiles|pmtiles>``), so
no upload can name a path; given packs keep their own path and cannot be deleted through the API.
An upload is checked once, in an import worker (:func:`app.tilepacks.check_pack`), and the
verdict is kept as ``<slug>.<kind>.verdict.json`` (the description, with the file's size and
modification time): a start opens such a pack without checking it again (every stored pack was
re-read at each start: 30 s and 1.4 GB with hostile packs). The lock only guards the table of
packs; no user's file is read while it is held.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import threading
from pathlib import Path

from app.tilepacks import PackInfo, TilePack, TilePackError, open_pack, pack_name, sniff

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
        self._reserved: set[str] = set()
        self._lock = threading.Lock()

    def load_given(self, files: list[Path]) -> None:
        """Open the packs given at start; raise :class:`TilePackError` on the first bad one."""
        for path in files:
            pack = open_pack(path.resolve(), self._free_name(pack_name(path.stem)), uploaded=False)
            self._packs[pack.info.name] = pack

    def load_uploaded(self) -> None:
        """Open the packs uploaded earlier by their verdicts; one without is checked now."""
        if not self.upload_dir.is_dir():
            return
        for path in sorted(self.upload_dir.iterdir()):
            if path.suffix not in (".mbtiles", ".pmtiles") or not path.is_file():
                continue
            name = self._free_name(path.stem)
            info = read_verdict(path, name)
            try:
                pack = open_pack(path, name, uploaded=True, info=info)
            except TilePackError as exc:
                log.warning("skipping stored imagery pack: %s", exc)
                continue
            if info is None:
                write_verdict(path, pack.info)
            self._packs[pack.info.name] = pack

    def get(self, name: str) -> TilePack | None:
        """The pack called ``name``, if any."""
        return self._packs.get(name)

    def all(self) -> list[TilePack]:
        """Every pack, given ones first, then uploads, each in name order."""
        return sorted(self._packs.values(), key=lambda p: (p.info.uploaded, p.info.name))

    def reserve(self, filename: str) -> tuple[str, str]:
        """Return (pack name, label) for an upload and hold the name until :meth:`release`."""
        label = Path(filename).name or "upload"
        with self._lock:
            name = self._free_name(pack_name(Path(label).stem))
            self._reserved.add(name)
        return name, label

    def release(self, name: str) -> None:
        """Give back a name :meth:`reserve` held (the upload was refused or is stored)."""
        with self._lock:
            self._reserved.discard(name)

    def add_checked(self, received: Path, info: PackInfo) -> TilePack:
        """Keep a received file that :func:`~app.tilepacks.check_pack` passed as ``info``."""
        kind = sniff(received)
        self.upload_dir.mkdir(parents=True, exist_ok=True)
        target = self.upload_dir / f"{info.name}.{kind}"
        received.replace(target)
        write_verdict(target, info)
        pack = open_pack(target, info.name, uploaded=True, info=info)
        with self._lock:
            self._packs[info.name] = pack
            self._reserved.discard(info.name)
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
        verdict_path(pack.path).unlink(missing_ok=True)
        return True

    def close(self) -> None:
        """Close every pack."""
        for pack in self._packs.values():
            pack.close()
        self._packs.clear()

    def _free_name(self, base: str) -> str:
        name, n = base, 2
        while name in self._packs or name in self._reserved:
            name = f"{base}-{n}"
            n += 1
        return name


def verdict_path(pack: Path) -> Path:
    """Where the verdict of the pack file ``pack`` is kept."""
    return pack.with_name(pack.name + ".verdict.json")


def write_verdict(pack: Path, info: PackInfo) -> None:
    """Keep the check's verdict with the file's size and modification time."""
    st = pack.stat()
    record = {"size": st.st_size, "mtime_ns": st.st_mtime_ns, "info": info.to_record()}
    tmp = verdict_path(pack).with_suffix(".tmp")
    tmp.write_text(json.dumps(record))
    tmp.replace(verdict_path(pack))


def read_verdict(pack: Path, name: str) -> PackInfo | None:
    """Return the kept description of ``pack`` if it is of this very file, else None."""
    with contextlib.suppress(OSError, ValueError, KeyError, TypeError):
        record = json.loads(verdict_path(pack).read_text())
        st = pack.stat()
        if record["size"] == st.st_size and record["mtime_ns"] == st.st_mtime_ns:
            info = PackInfo.from_record(record["info"])
            return PackInfo.from_record({**info.to_record(), "name": name})
    return None
