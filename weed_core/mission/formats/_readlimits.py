"""Limits checked while a mission file is read, before any reader builds objects from it.

The readers parse a whole document and the model then refuses more than 10,000 items; a
small hostile file (a GeoJSON line of a million coordinates, a KML of millions of empty
elements) used to cost seconds and hundreds of MB before that refusal. Every upload passes
one of these scans first, and the scans are cheap by construction:

- JSON (native, GeoJSON, QGC plan): strings are blanked with one regular expression, the
  structural bytes kept with ``bytes.translate``, and numpy counts nesting depth, values and
  the largest array or object; no Python object per value is ever made.
- XML (GPX, KML): expat with handlers that only count, stopping at the first limit; DTDs and
  entity declarations are refused on sight, as ``defusedxml`` refuses them.
- KMZ: the central directory (entry count, declared sizes, ratio) first, then the KML member
  is inflated through a bounded stream (a lying header cannot pass the cap) and scanned.
- WPL: line count.

A refusal is a :class:`~weed_core.mission.errors.MissionError` that names the file and the
limit, like any other bad input.
"""

from __future__ import annotations

import io
import re
import zipfile
import zlib
from dataclasses import dataclass
from typing import Final
from xml.parsers import expat

import numpy as np

from weed_core.mission.errors import MissionError
from weed_core.mission.model import MAX_ITEMS, MAX_ROUTES, MAX_WAYPOINTS_PER_ROUTE


@dataclass(frozen=True)
class ReadLimits:
    """What one mission file may hold; the defaults fit every mission the model accepts."""

    max_depth: int = 32
    """JSON or XML nesting levels (a mission needs about 8; GeoJSON polygons about 7)."""
    max_container_items: int = 4 * MAX_ITEMS + MAX_ROUTES
    """Members of one JSON array or object (a GeoJSON feature list holds every item)."""
    max_json_values: int = 1_000_000
    """Separators (commas) in one JSON document: an upper bound of its values."""
    max_xml_elements: int = 250_000
    """Elements in one XML document (a GPX or KML waypoint takes 2-4)."""
    max_lines: int = MAX_ROUTES * MAX_WAYPOINTS_PER_ROUTE // 4
    """Lines of a WPL waypoint list (one item a line)."""
    max_archive_entries: int = 1000
    """Members of a KMZ archive."""
    max_archive_bytes: int = 50 * 1024 * 1024
    """Total uncompressed bytes of a KMZ archive (declared, and as inflated)."""
    max_archive_ratio: int = 100
    """Uncompressed / compressed size of a KMZ member above 1 MB (a zip bomb's is ~1000)."""


DEFAULT_LIMITS: Final = ReadLimits()

# A JSON string with its escapes, written as an unrolled loop so it never backtracks.
_JSON_STRING = re.compile(rb'"[^"\\]*(?:\\.[^"\\]*)*"', re.DOTALL)
_KEEP = b"[]{},"
_DROP_ALL_BUT_STRUCTURE = bytes(b for b in range(256) if b not in _KEEP)
_OPEN_SQ, _OPEN_CURLY, _CLOSE_SQ, _CLOSE_CURLY, _COMMA = (ord(c) for c in "[{]},")


def _refuse(file: str, message: str, item: str = "document") -> MissionError:
    return MissionError.single(file, item, "", message)


def scan_json(data: bytes, file: str, limits: ReadLimits = DEFAULT_LIMITS) -> None:
    """Refuse a JSON document that nests, or holds values, past ``limits``; no parse."""
    structure = _JSON_STRING.sub(b'""', data).translate(None, _DROP_ALL_BUT_STRUCTURE)
    arr = np.frombuffer(structure, dtype=np.uint8)
    commas = arr == _COMMA
    n_commas = int(np.count_nonzero(commas))
    if n_commas > limits.max_json_values:
        raise _refuse(
            file,
            f"holds more than {limits.max_json_values} values ({n_commas + 1}); "
            "no mission is that large",
        )
    opens = (arr == _OPEN_SQ) | (arr == _OPEN_CURLY)
    closes = (arr == _CLOSE_SQ) | (arr == _CLOSE_CURLY)
    depth = np.cumsum(opens.astype(np.int32) - closes.astype(np.int32))
    deepest = int(depth.max()) if depth.size else 0
    if deepest > limits.max_depth:
        raise _refuse(
            file,
            f"nested too deeply: {deepest} levels; the limit is {limits.max_depth} "
            "(missions need 8)",
        )
    # A comma at depth d belongs to the latest container opened to depth d. Sorting the opens
    # and commas by depth (stably: a radix sort on uint8 keys) lines each container up with
    # its commas, so one cumulative sum numbers the containers and bincount counts commas.
    events = opens | commas
    keys = np.clip(depth[events], 0, 255).astype(np.uint8)
    is_open = opens[events][np.argsort(keys, kind="stable")]
    container = np.cumsum(is_open)[~is_open]
    if container.size:
        largest = int(np.bincount(container).max()) + 1
        if largest > limits.max_container_items:
            raise _refuse(
                file,
                f"a list or object holds {largest} members; the limit is "
                f"{limits.max_container_items}",
            )


class _XmlLimitError(Exception):
    """Raised from an expat handler to stop the parse at the first limit passed."""


def scan_xml(data: bytes, file: str, limits: ReadLimits = DEFAULT_LIMITS) -> None:
    """Refuse an XML document past ``limits`` (elements, depth) or with a DTD; no tree built.

    Malformed XML is left to the reader, which says where it is malformed.
    """
    if b"<!" not in data:
        # No comment, CDATA or DTD: every "<" is markup, so the start tags count at C speed
        # (3.9 M empty elements refused in milliseconds instead of expat's 0.6 s to the cap).
        starts = data.count(b"<") - data.count(b"</") - data.count(b"<?")
        if starts > limits.max_xml_elements:
            raise _refuse(file, _too_many_elements(limits))
    parser = expat.ParserCreate()
    count = depth = 0
    reason = ""

    def stop(why: str) -> None:
        nonlocal reason
        reason = why
        raise _XmlLimitError(why)

    def start(_name: str, _attrs: object) -> None:
        nonlocal count, depth
        count += 1
        depth += 1
        if count > limits.max_xml_elements:
            stop(_too_many_elements(limits))
        if depth > limits.max_depth:
            stop(f"nested too deeply: XML past {limits.max_depth} levels")

    def end(_name: str) -> None:
        nonlocal depth
        depth -= 1

    def dtd(*_args: object) -> None:
        stop("XML with a DTD is refused (entities could expand without bound)")

    def entity(*_args: object) -> None:
        stop("XML entity declarations are refused")

    def external(*_args: object) -> int:
        stop("XML external references are refused")
        return 0

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.StartDoctypeDeclHandler = dtd
    parser.EntityDeclHandler = entity
    parser.ExternalEntityRefHandler = external
    try:
        for offset in range(0, max(len(data), 1), 1 << 16):
            parser.Parse(data[offset : offset + (1 << 16)], False)
        parser.Parse(b"", True)
    except _XmlLimitError:
        raise _refuse(file, reason) from None
    except (expat.ExpatError, ValueError, LookupError):
        return  # not well-formed: the reader reports where


def _too_many_elements(limits: ReadLimits) -> str:
    return f"holds more than {limits.max_xml_elements} XML elements; no mission has so many"


def scan_lines(data: bytes, file: str, limits: ReadLimits = DEFAULT_LIMITS) -> None:
    """Refuse a line-based file (WPL) with more lines than ``limits`` allow."""
    lines = data.count(b"\n") + 1
    if lines > limits.max_lines:
        raise _refuse(file, f"{lines} lines; the limit is {limits.max_lines}")


_ZIP_ERRORS = (zipfile.BadZipFile, zlib.error, EOFError, NotImplementedError, ValueError, OSError)


def scan_kmz(data: bytes, file: str, limits: ReadLimits = DEFAULT_LIMITS) -> None:
    """Refuse a KMZ whose directory or inflated KML passes ``limits``; then scan the KML."""
    try:
        archive = zipfile.ZipFile(io.BytesIO(data))
    except _ZIP_ERRORS:
        return  # not a zip: the reader says so
    with archive:
        members = archive.infolist()
        if len(members) > limits.max_archive_entries:
            raise _refuse(
                file, f"{len(members)} entries; the limit is {limits.max_archive_entries}", "zip"
            )
        declared = sum(m.file_size for m in members)
        if declared > limits.max_archive_bytes:
            raise _refuse(
                file,
                f"expands to {declared} bytes; the limit is {limits.max_archive_bytes}",
                "archive",
            )
        for m in members:
            ratio = m.file_size / max(m.compress_size, 1)
            if ratio > limits.max_archive_ratio and m.file_size > 1_000_000:
                raise _refuse(
                    file,
                    f"compression ratio {ratio:.0f}:1 is over {limits.max_archive_ratio}:1 "
                    "(a zip bomb?)",
                    f"archive entry {m.filename[:80]!r}",
                )
        budget = limits.max_archive_bytes
        for m in members:
            if m.is_dir() or not m.filename.lower().endswith(".kml"):
                continue
            body = _inflate(archive, m, budget, file, limits)
            if body is None:
                return  # a corrupt entry: the reader says which
            budget -= len(body)
            scan_xml(body, f"{file}!{m.filename[:80]}", limits)


def _inflate(
    archive: zipfile.ZipFile, member: zipfile.ZipInfo, budget: int, file: str, limits: ReadLimits
) -> bytes | None:
    """Inflate one entry, at most ``budget`` bytes whatever its header says."""
    try:
        with archive.open(member) as stream:
            body = stream.read(budget + 1)
    except (*_ZIP_ERRORS, RuntimeError):
        return None
    if len(body) > budget:
        raise _refuse(
            file,
            f"expands past {limits.max_archive_bytes} bytes (the entry's header says less)",
            f"archive entry {member.filename[:80]!r}",
        )
    return body


_SCANS: Final = {
    "json": scan_json,
    "geojson": scan_json,
    "plan": scan_json,
    "gpx": scan_xml,
    "kml": scan_xml,
    "kmz": scan_kmz,
    "waypoints": scan_lines,
}


def scan(data: bytes, format_name: str, file: str, limits: ReadLimits = DEFAULT_LIMITS) -> None:
    """Run the scan of ``format_name`` on ``data``; raise MissionError past a limit."""
    check = _SCANS.get(format_name)
    if check is not None:
        check(data, file, limits)
