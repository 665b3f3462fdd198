"""KMZ: a zip holding a KML document (``doc.kml``, else the first ``.kml``), decompression capped.

A hostile archive can claim small sizes and expand hugely; every member's declared size and
ratio is checked first, and the KML is then read through a bounded stream so a lying header
cannot get past the cap either.
"""

from __future__ import annotations

import io
import zipfile
import zlib

from weed_core.mission.errors import MissionError
from weed_core.mission.formats import kml
from weed_core.mission.formats._common import (
    MAX_KMZ_MEMBERS,
    MAX_KMZ_RATIO,
    MAX_KMZ_UNCOMPRESSED_BYTES,
    Change,
    ExportResult,
    ImportOptions,
    check_size,
)
from weed_core.mission.model import Mission

MEDIA_TYPE = "application/vnd.google-earth.kmz"
# What a corrupt archive makes zipfile raise (bad headers give ValueError or OSError too;
# an encrypted member RuntimeError).
_ZIP_ERRORS = (
    zipfile.BadZipFile,
    zlib.error,
    EOFError,
    NotImplementedError,
    ValueError,
    OSError,
    RuntimeError,
)


def _kml_bytes(data: bytes, file: str) -> bytes:
    try:
        archive = zipfile.ZipFile(io.BytesIO(data))
    except _ZIP_ERRORS as exc:
        raise MissionError.single(file, "archive", "", f"not a zip archive: {exc}") from exc
    with archive:
        members = archive.infolist()
        if len(members) > MAX_KMZ_MEMBERS:
            raise MissionError.single(
                file, "archive", "", f"{len(members)} members; the limit is {MAX_KMZ_MEMBERS}"
            )
        total = sum(m.file_size for m in members)
        if total > MAX_KMZ_UNCOMPRESSED_BYTES:
            raise MissionError.single(
                file,
                "archive",
                "",
                f"expands to {total} bytes; the limit is {MAX_KMZ_UNCOMPRESSED_BYTES}",
            )
        for m in members:
            if m.file_size > MAX_KMZ_RATIO * max(m.compress_size, 1) and m.file_size > 1_000_000:
                raise MissionError.single(
                    file,
                    f"archive member {m.filename[:80]!r}",
                    "",
                    f"compression ratio {m.file_size / max(m.compress_size, 1):.0f}:1 is over "
                    f"{MAX_KMZ_RATIO}:1 (a zip bomb?)",
                )
        kmls = [m for m in members if m.filename.lower().endswith(".kml") and not m.is_dir()]
        if not kmls:
            raise MissionError.single(file, "archive", "", "no .kml document inside")
        chosen = next((m for m in kmls if m.filename.lower() == "doc.kml"), kmls[0])
        try:
            with archive.open(chosen) as stream:
                body = stream.read(MAX_KMZ_UNCOMPRESSED_BYTES + 1)
        except _ZIP_ERRORS as exc:
            raise MissionError.single(
                file, f"archive member {chosen.filename[:80]!r}", "", f"cannot be read: {exc}"
            ) from exc
        if len(body) > MAX_KMZ_UNCOMPRESSED_BYTES:
            raise MissionError.single(
                file, f"archive member {chosen.filename[:80]!r}", "", "expands past the size limit"
            )
        return body


def read(
    data: bytes,
    file: str,
    notes: list[Change] | None = None,
    options: ImportOptions | None = None,
) -> Mission:
    """Read a KMZ archive."""
    check_size(data, file)
    return kml.read(_kml_bytes(data, file), f"{file}!doc.kml", notes, options)


def write(mission: Mission) -> ExportResult:
    """Write a KMZ archive with one ``doc.kml``."""
    body, dropped = kml.to_kml(mission)
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("doc.kml", body)
    return ExportResult(buffer.getvalue(), MEDIA_TYPE, ".kmz", dropped)
