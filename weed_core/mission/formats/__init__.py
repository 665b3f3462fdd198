"""Mission files: read any supported format, write any supported format.

>>> sorted(FORMATS)
['geojson', 'gpx', 'json', 'kml', 'kmz', 'plan', 'waypoints']

:func:`read_mission` picks the format by file name, or by content when the name says nothing;
every bad input raises :class:`~weed_core.mission.errors.MissionError` with located problems.
:func:`write_mission` returns an :class:`ExportResult` whose ``dropped`` lists what a lossy
format could not keep. Imports and exports both report in :class:`Change` entries (what was
changed, dropped or interpreted, and where in the file).
"""

from __future__ import annotations

import importlib
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol, cast

from weed_core.mission.errors import MissionError, Problem
from weed_core.mission.formats._common import (
    MAX_FILE_BYTES,
    Change,
    ExportResult,
    ImportOptions,
    check_size,
    dropped,
)
from weed_core.mission.formats._extent import check_extent
from weed_core.mission.formats._readlimits import scan
from weed_core.mission.model import Mission

__all__ = [
    "FORMATS",
    "Change",
    "ExportResult",
    "Format",
    "ImportOptions",
    "ImportResult",
    "MissionError",
    "Problem",
    "detect_format",
    "format_for_filename",
    "import_mission",
    "load_mission",
    "mission_name_from_filename",
    "read_mission",
    "write_mission",
]


class _Reader(Protocol):
    def __call__(
        self,
        data: bytes,
        file: str,
        notes: list[Change] | None = None,
        options: ImportOptions | None = None,
    ) -> Mission: ...


@dataclass(frozen=True)
class Format:
    """One file format: its name, extensions (first is the one written), media type, module."""

    name: str
    extensions: tuple[str, ...]
    media_type: str
    module: str
    lossless: bool
    description: str

    def _impl(self) -> object:
        return importlib.import_module(f"weed_core.mission.formats.{self.module}")

    def read(
        self,
        data: bytes,
        file: str,
        notes: list[Change] | None = None,
        options: ImportOptions | None = None,
    ) -> Mission:
        """Read a mission in this format."""
        try:
            impl = self._impl()
        except ModuleNotFoundError as exc:  # a format still being written
            raise MissionError.single(
                file, "file", "", f"reading {self.name} is not available yet"
            ) from exc
        return cast(_Reader, impl.read)(data, file, notes, options)  # type: ignore[attr-defined]

    def write(self, mission: Mission) -> ExportResult:
        """Write a mission in this format."""
        return cast(ExportResult, self._impl().write(mission))  # type: ignore[attr-defined]


FORMATS: dict[str, Format] = {
    f.name: f
    for f in (
        Format(
            "json",
            (".mission.json", ".json"),
            "application/vnd.weed.mission+json",
            "native",
            True,
            "native weed mission (JSON, versioned)",
        ),
        Format(
            "geojson",
            (".geojson",),
            "application/geo+json",
            "geojson",
            True,
            "GeoJSON (RFC 7946) with weed roles",
        ),
        Format(
            "plan",
            (".plan",),
            "application/vnd.qgroundcontrol.plan+json",
            "qgc_plan",
            False,
            "QGroundControl plan",
        ),
        Format(
            "waypoints",
            (".waypoints", ".txt"),
            "text/plain",
            "wpl",
            False,
            "QGC WPL 110 waypoint list",
        ),
        Format("gpx", (".gpx",), "application/gpx+xml", "gpx", False, "GPX 1.1"),
        Format("kml", (".kml",), "application/vnd.google-earth.kml+xml", "kml", False, "KML"),
        Format("kmz", (".kmz",), "application/vnd.google-earth.kmz", "kmz", False, "KMZ"),
    )
}


@dataclass(frozen=True)
class ImportResult:
    """A mission read from a file, with what the reader changed, dropped or interpreted."""

    mission: Mission
    format: str
    notes: list[Change] = field(default_factory=list)


def format_for_filename(filename: str) -> Format | None:
    """Return the format a file name's extension names, or None."""
    lower = filename.lower()
    best: tuple[int, Format] | None = None
    for fmt in FORMATS.values():
        for ext in fmt.extensions:
            if lower.endswith(ext) and (best is None or len(ext) > best[0]):
                best = (len(ext), fmt)
    return best[1] if best else None


# Extensions a mission file name may end in: every format's, and QGC's legacy ".mission".
_KNOWN_EXTENSIONS = tuple(
    sorted({e for f in FORMATS.values() for e in f.extensions} | {".mission"}, key=len)
)[::-1]


def mission_name_from_filename(filename: str) -> str:
    """Name a mission after its file: the whole stem, minus only known mission extensions.

    ``gpx1.1_with_extensions.gpx`` is "gpx1.1_with_extensions" (a dot inside a name is part
    of it), ``wpt.gpx.geojson`` "wpt" (a conversion's name keeps its source's), a path's
    folders are left out, and a name of extensions only gives "".
    """
    name = filename.replace("\\", "/").rsplit("/", 1)[-1].strip()
    stripped = True
    while stripped:
        stripped = False
        for ext in _KNOWN_EXTENSIONS:
            if name.lower().endswith(ext) and len(name) > len(ext):
                name, stripped = name[: -len(ext)].rstrip(), True
                break
    return "" if name.lower() in _KNOWN_EXTENSIONS else name


_GEOJSON_TYPE = re.compile(
    rb'"type"\s*:\s*"(FeatureCollection|Feature|Point|MultiPoint|LineString|MultiLineString|'
    rb'Polygon|MultiPolygon|GeometryCollection)"'
)


# A QGC legacy .mission: QGC sorts keys, so its firmware key comes within the first few lines.
_QGC_MISSION = re.compile(rb'"(firmwareType|MAV_AUTOPILOT|plannedHomePosition)"\s*:')


def _sniff(data: bytes) -> Format | None:
    head = data[:4096].lstrip(b"\xef\xbb\xbf \t\r\n")
    if head.startswith(b"PK\x03\x04"):
        return FORMATS["kmz"]
    if head.startswith(b"QGC WPL"):
        return FORMATS["waypoints"]
    if head.startswith(b"{"):
        if b'"fileType"' in head and b'"Plan"' in head:
            return FORMATS["plan"]
        if _QGC_MISSION.search(head) and b'"weed-mission"' not in head:
            return FORMATS["plan"]  # QGC's legacy .mission: the plan reader reads it
        if _GEOJSON_TYPE.search(head):
            return FORMATS["geojson"]
        return FORMATS["json"]
    if head.startswith(b"<"):
        lower = head.lower()
        if b"<gpx" in lower:
            return FORMATS["gpx"]
        if b"<kml" in lower:
            return FORMATS["kml"]
    return None


def detect_format(data: bytes, filename: str) -> Format:
    """Pick the format from the content where it is unambiguous, else from the file name."""
    by_name = format_for_filename(filename)
    sniffed = _sniff(data)
    # A ".json" may be GeoJSON or a QGC plan; trust the content for JSON-family files.
    family = ("json", "geojson", "plan")
    if by_name is not None and by_name.name == "json" and sniffed is not None:
        return sniffed if sniffed.name in family else by_name
    if by_name is not None:
        return by_name
    if sniffed is not None:
        return sniffed
    names = ", ".join(ext for f in FORMATS.values() for ext in f.extensions)
    raise MissionError.single(
        filename, "file", "", f"unknown format: use one of {names} (content not recognised)"
    )


def import_mission(
    data: bytes, filename: str, options: ImportOptions | None = None
) -> ImportResult:
    """Read a mission and say what the reader changed or ignored; raise MissionError if bad."""
    check_size(data, filename)
    fmt = detect_format(data, filename)
    # Counts and nesting are checked before a reader builds a single object (_readlimits).
    scan(data, fmt.name, filename)
    notes: list[Change] = []
    try:
        mission = fmt.read(data, filename, notes, options)
    except MissionError:
        raise
    except RecursionError as exc:
        raise MissionError.single(filename, "document", "", "nested too deeply") from exc
    check_extent(mission, filename)
    return ImportResult(mission, fmt.name, notes)


def read_mission(data: bytes, filename: str) -> Mission:
    """Read a mission from bytes, the format by extension or content; raise MissionError."""
    return import_mission(data, filename).mission


def load_mission(path: str | Path) -> Mission:
    """Load a mission file; raise MissionError (also for a missing or oversized file)."""
    p = Path(path)
    try:
        size = p.stat().st_size
        if size > MAX_FILE_BYTES:  # refuse before reading it all into memory
            raise MissionError.single(
                str(p), "file", "", f"{size} bytes is more than the {MAX_FILE_BYTES} byte limit"
            )
        data = p.read_bytes()
    except OSError as exc:
        raise MissionError.single(str(p), "file", "", exc.strerror or str(exc)) from exc
    return read_mission(data, str(p))


def write_mission(mission: Mission, fmt: str) -> ExportResult:
    """Write a mission in a format named by name ("plan") or extension (".plan", "x.plan")."""
    chosen = FORMATS.get(fmt.lower().lstrip("."))
    if chosen is None:
        chosen = format_for_filename(fmt if "." in fmt else f".{fmt}")
    if chosen is None:
        raise ValueError(f"unknown format {fmt!r}; known: {', '.join(FORMATS)}")
    result = chosen.write(mission)
    if chosen.name not in ("json", "geojson") and _has_foreign_properties(mission):
        note = dropped("properties kept from imported files (only GeoJSON and JSON hold them)")
        result.dropped.append(note)
    if chosen.name not in ("json", "geojson"):
        result.dropped.extend(dropped(what) for what in planner_drops(mission))
    return result


def planner_drops(mission: Mission) -> list[str]:
    """Say which planner inputs (survey, interest areas, values) only JSON and GeoJSON hold."""
    out: list[str] = []
    if mission.survey is not None:
        out.append("the survey (area, target class, reserve, end): only JSON and GeoJSON hold it")
    if mission.interest_areas:
        out.append(
            f"{len(mission.interest_areas)} interest area(s): only JSON and GeoJSON hold them"
        )
    if any(p.value != 1.0 for p in mission.points_of_interest):
        out.append("values of points of interest: only JSON and GeoJSON hold them")
    return out


def _has_foreign_properties(mission: Mission) -> bool:
    """Tell whether any item carries properties another tool wrote."""
    groups = (
        mission.routes,
        mission.obstacles,
        mission.nogo,
        mission.points_of_interest,
        mission.interest_areas,
        mission.world.obstacles,
        mission.world.hazards,
        mission.world.targets,
    )
    fence = mission.geofence is not None and bool(mission.geofence.properties)
    return fence or any(item.properties for group in groups for item in group)
