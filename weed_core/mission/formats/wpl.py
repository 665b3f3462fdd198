"""QGC WPL 110 ``.waypoints`` text files: one row of 12 fields per item.

QGC writes the fields tab-separated; some ArduPilot test missions separate them with spaces,
and pymavlink splits on any whitespace, so reading does too. Writing uses tabs.

Row 0 is home (the mission origin). The rows after it are the primary route as MAVLink items
(see :mod:`weed_core.mission.formats._mavlink`). The format has no fence, rally or world data.
``QGC WPL 120`` files (no home row) are read too. A line that starts with ``#`` is a comment,
skipped as pymavlink's ``mavwp`` loader skips it (ArduPilot's autotest missions annotate their
items so); the import report says how many were skipped.
"""

from __future__ import annotations

import math
from typing import Any

from weed_core.mission.errors import MissionError
from weed_core.mission.formats._common import (
    Change,
    ExportResult,
    ImportOptions,
    check_size,
    decode_text,
    dropped,
    validate_mission,
)
from weed_core.mission.formats._mavlink import FRAME_GLOBAL, MavItem, items_to_route, route_to_items
from weed_core.mission.model import FORMAT_NAME, FORMAT_VERSION, Mission

MEDIA_TYPE = "text/plain"
FIELDS = 12


def _number(text: str, file: str, label: str, field: str) -> float:
    try:
        value = float(text)
    except ValueError as exc:
        raise MissionError.single(file, label, field, f"not a number: {text[:30]!r}") from exc
    if not math.isfinite(value):
        raise MissionError.single(file, label, field, f"{text[:30]!r} is not a finite number")
    return value


def _parse_rows(
    text: str, file: str, notes: list[Change]
) -> tuple[int, list[tuple[str, list[float]]]]:
    lines = text.splitlines()
    header = lines[0].split() if lines else []
    if len(header) != 3 or header[:2] != ["QGC", "WPL"] or header[2] not in ("110", "120"):
        raise MissionError.single(file, "line 1", "header", 'expected "QGC WPL 110"')
    rows = []
    comments: list[int] = []
    for n, line in enumerate(lines[1:], start=2):
        if line.startswith("#"):  # only in column 1, as mavwp has it: " # x" is a bad row
            comments.append(n)
            continue
        if not line.strip():
            continue
        fields = line.split()  # tabs or spaces, as pymavlink reads them
        label = f"line {n}"
        if len(fields) != FIELDS:
            raise MissionError.single(
                file, label, "", f"has {len(fields)} fields, expected {FIELDS}"
            )
        names = ("index", "current", "frame", "command", "param1", "param2", "param3", "param4")
        values = [_number(f, file, label, name) for f, name in zip(fields[:8], names, strict=True)]
        values += [
            _number(f, file, label, name)
            for f, name in zip(
                fields[8:], ("latitude", "longitude", "altitude", "autocontinue"), strict=True
            )
        ]
        rows.append((label, values))
    if comments:
        where = (
            f"line {comments[0]}" if len(comments) == 1 else f"lines {comments[0]}-{comments[-1]}"
        )
        notes.append(
            dropped(f"{len(comments)} comment line(s) (#) skipped, as pymavlink does", where)
        )
    return int(header[2]), rows


def read(
    data: bytes,
    file: str,
    notes: list[Change] | None = None,
    options: ImportOptions | None = None,
) -> Mission:
    """Read a WPL 110 (or 120) waypoint file."""
    check_size(data, file)
    notes = notes if notes is not None else []
    version, rows = _parse_rows(decode_text(data, file), file, notes)
    origin: dict[str, Any] | None = None
    if version == 110 and rows:
        _, home_row = rows.pop(0)
        origin = {"lat": home_row[8], "lon": home_row[9]}
    items = [
        MavItem(label, int(v[3]), int(v[2]), (v[4], v[5], v[6], v[7], v[8], v[9], v[10]))
        for label, v in rows
    ]
    here = (origin["lat"], origin["lon"]) if origin is not None else None
    route = items_to_route(items, file, notes, home=here)
    if origin is None:
        origin = {"lat": route["waypoints"][0]["lat"], "lon": route["waypoints"][0]["lon"]}
    doc = {"format": FORMAT_NAME, "version": FORMAT_VERSION, "origin": origin, "routes": [route]}
    return validate_mission(doc, file)


def _field(value: float | None) -> str:
    if value is None:
        return "0"  # WPL has no NaN; QGC writes 0 for an unset yaw
    return repr(float(value)) if value != int(value) else str(int(value))


def write(mission: Mission) -> ExportResult:
    """Write the primary route as WPL 110 with the origin as home row."""
    lost: list[Change] = []
    items = route_to_items(mission, lost)
    if mission.geofence or mission.nogo or mission.obstacles or mission.rally_points:
        lost.append(dropped("geofence, no-go areas, obstacles and rally points (WPL has none)"))
    home = (0.0, 0.0, 0.0, 0.0, mission.origin.lat, mission.origin.lon, 0.0)
    rows = [MavItem("home", 16, FRAME_GLOBAL, home), *items]
    lines = ["QGC WPL 110"]
    for index, item in enumerate(rows):
        fields = [str(index), "1" if index == 0 else "0", str(item.frame), str(item.command)]
        fields += [_field(p) for p in item.params]
        fields.append("1")
        lines.append("\t".join(fields))
    return ExportResult(("\n".join(lines) + "\n").encode(), MEDIA_TYPE, ".waypoints", lost)
