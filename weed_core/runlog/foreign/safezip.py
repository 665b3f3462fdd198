"""Unpack an uploaded zip (a rosbag2 folder) with every size counted while it is written.

A zip's central directory can lie about sizes, so the caps are applied to the bytes actually
inflated, not to what the entries declare: entry count, total uncompressed bytes, and the ratio
of inflated to stored bytes per entry (a zip bomb). Entry names that are absolute, climb out
with ``..``, name a drive, or are symlinks are refused before anything is written.
"""

from __future__ import annotations

import stat
import zipfile
import zlib
from pathlib import Path, PurePosixPath

from weed_core.runlog.errors import LogTooLargeError, RunLogError

MAX_ENTRIES = 1000
MAX_TOTAL_BYTES = 4 * 1024**3
MAX_RATIO = 200  # inflated / stored bytes per entry; rosbag2 SQLite compresses ~5-30x
# A rosbag2 metadata.yaml is a few KiB (about 1 KiB a topic); a 1.09 MB zip whose 11.9 MB
# metadata.yaml passed the ratio took 340 s and 2.4 GB in the YAML parsers.
MAX_METADATA_BYTES = 1024 * 1024
_PIECE = 1024 * 1024


def _safe_name(shown: str, name: str) -> PurePosixPath:
    p = PurePosixPath(name.replace("\\", "/"))
    if p.is_absolute() or ".." in p.parts or (p.parts and ":" in p.parts[0]):
        raise RunLogError(shown, f"zip entry {name!r} points outside the bag folder")
    return p


def unpack(shown: str, src: Path, dest: Path, max_total_bytes: int = MAX_TOTAL_BYTES) -> list[Path]:
    """Unpack ``src`` into the (new, empty) folder ``dest``; return the files written.

    ``shown`` names the upload in errors. Raises :class:`RunLogError` for a broken or hostile
    zip, :class:`LogTooLargeError` when a cap is passed (the partial output is left to the
    caller, who deletes ``dest``).
    """
    try:
        zf = zipfile.ZipFile(src)
    except (zipfile.BadZipFile, OSError) as exc:
        raise RunLogError(shown, f"not a readable zip: {exc}") from exc
    written: list[Path] = []
    with zf:
        infos = zf.infolist()
        if len(infos) > MAX_ENTRIES:
            raise LogTooLargeError(
                shown, "the zip's entry count", len(infos), MAX_ENTRIES, "entries"
            )
        for info in infos:
            rel = _safe_name(shown, info.filename)
            if stat.S_ISLNK(info.external_attr >> 16):
                raise RunLogError(shown, f"zip entry {info.filename!r} is a symbolic link")
        total = 0
        for info in infos:
            rel = _safe_name(shown, info.filename)
            if info.is_dir() or not rel.parts:
                continue
            target = dest.joinpath(*rel.parts)
            target.parent.mkdir(parents=True, exist_ok=True)
            limit = max(info.compress_size, 1) * MAX_RATIO
            if rel.name == "metadata.yaml" and info.file_size > MAX_METADATA_BYTES:
                what = f"zip entry {info.filename!r}"
                raise LogTooLargeError(shown, what, info.file_size, MAX_METADATA_BYTES)
            n = 0
            try:
                with zf.open(info) as inp, target.open("wb") as out:
                    while piece := inp.read(_PIECE):
                        n += len(piece)
                        total += len(piece)
                        if rel.name == "metadata.yaml" and n > MAX_METADATA_BYTES:
                            raise LogTooLargeError(
                                shown, f"zip entry {info.filename!r}", n, MAX_METADATA_BYTES
                            )
                        if n > limit and n > _PIECE:
                            raise RunLogError(
                                shown,
                                f"zip entry {info.filename!r} inflates more than {MAX_RATIO} "
                                "times its stored size (a zip bomb?)",
                            )
                        if total > max_total_bytes:
                            raise LogTooLargeError(
                                shown, "the zip's uncompressed content", total, max_total_bytes
                            )
                        out.write(piece)
            except (
                zipfile.BadZipFile,
                zlib.error,
                EOFError,
                NotImplementedError,
                RuntimeError,
            ) as exc:
                raise RunLogError(shown, f"zip entry {info.filename!r}: {exc}") from exc
            written.append(target)
    return written
