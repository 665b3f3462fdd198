"""Pieces every format shares: the export result, strict JSON, limits and validation at the edge."""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from typing import Any, Final, Literal

from pydantic import ValidationError

from weed_core.mission.errors import MissionError, Problem, problems_from_validation
from weed_core.mission.model import Mission

MAX_FILE_BYTES: Final = 20 * 1024 * 1024  # refused before parsing
MAX_KMZ_UNCOMPRESSED_BYTES: Final = 50 * 1024 * 1024
MAX_KMZ_RATIO: Final = 100  # uncompressed / compressed, per member
MAX_KMZ_MEMBERS: Final = 1000


ChangeKind = Literal["changed", "dropped", "interpreted"]


@dataclass(frozen=True)
class Change:
    """One thing an import or export changed, dropped or interpreted, and where in the file.

    Imports and exports report in this one type, so ``weed validate``, ``info`` and ``convert``,
    the HTTP import and the UI all show the same list. ``kind``: ``changed`` (a value was
    rewritten: a speed clamped, a circle turned into a polygon), ``dropped`` (something the
    target cannot hold or the reader ignores), ``interpreted`` (how a feature without our
    markings was taken: a foreign LineString as a route). ``where`` is the file's own location
    (``mission.cruiseSpeed``, ``features[2]``, ``line 5``) or empty for the whole file.
    """

    kind: ChangeKind
    where: str
    message: str

    def __str__(self) -> str:
        head = f"{self.where}: " if self.where else ""
        return f"{head}{self.kind}: {self.message}"

    def as_dict(self) -> dict[str, str]:
        """Return the change as plain JSON data (``kind``, ``where``, ``message``)."""
        return {"kind": self.kind, "where": self.where, "message": self.message}


def changed(where: str, message: str) -> Change:
    """Build a ``changed`` entry: a value rewritten on the way in or out."""
    return Change("changed", where, message)


def dropped(message: str, where: str = "") -> Change:
    """Build a ``dropped`` entry: something not kept."""
    return Change("dropped", where, message)


def interpreted(where: str, message: str) -> Change:
    """Build an ``interpreted`` entry: how an unmarked item was taken."""
    return Change("interpreted", where, message)


PolygonRole = Literal["obstacle", "nogo", "geofence"]
PointsRole = Literal["route", "poi"]


@dataclass(frozen=True)
class ImportOptions:
    """Choices a user makes at import.

    ``polygons``: what a polygon without our ``role`` becomes, in every format that has
    polygons (a known obstacle, a no-go area, or the geofence: the first polygon, further ones
    dropped with a note). ``points``: what the points of a file that holds only points become
    (a route through them in file order, or points of interest); a file with a route places its
    points by distance whatever this says.
    """

    polygons: PolygonRole = "obstacle"
    points: PointsRole = "route"


@dataclass(frozen=True)
class ExportResult:
    """An exported mission: the bytes, their media type, the file extension, what was lost."""

    data: bytes
    media_type: str
    extension: str
    dropped: list[Change] = field(default_factory=list)


def check_size(data: bytes, file: str) -> None:
    """Refuse input larger than :data:`MAX_FILE_BYTES`."""
    if len(data) > MAX_FILE_BYTES:
        raise MissionError.single(
            file,
            "file",
            "",
            f"{len(data)} bytes is more than the {MAX_FILE_BYTES // (1024 * 1024)} MB limit",
        )


def decode_text(data: bytes, file: str) -> str:
    """Decode UTF-8 text (a byte-order mark is allowed) or say where it is not UTF-8."""
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise MissionError.single(
            file, "file", "", f"not UTF-8 text (byte {exc.start}: {exc.reason})"
        ) from exc


def _refuse_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a number a mission may hold")


def parse_json(data: bytes, file: str) -> Any:
    """Parse strict JSON: no NaN or Infinity tokens, bounded nesting.

    A number that overflows to infinity (``1e400``) parses, and the model then refuses it
    with the item and field it is in (every model field refuses non-finite numbers). Nesting
    is bounded by the C parser's recursion guard (about a thousand levels): deeper input
    raises RecursionError at once, which is refused here; a mission needs about eight.
    """
    check_size(data, file)
    text = decode_text(data, file)
    try:
        return json.loads(text, parse_constant=_refuse_constant)
    except json.JSONDecodeError as exc:
        raise MissionError.single(
            file, "document", "", f"not valid JSON: {exc.msg} at line {exc.lineno} col {exc.colno}"
        ) from exc
    except RecursionError as exc:
        raise MissionError.single(
            file, "document", "", "nested too deeply (a mission needs about 8 levels)"
        ) from exc
    except ValueError as exc:
        raise MissionError.single(file, "document", "", f"not valid JSON: {exc}") from exc


def dump_json(value: Any, indent: int | None = 2) -> bytes:
    """Dump JSON the way every writer here does: UTF-8, no NaN, a trailing newline."""
    return (json.dumps(value, indent=indent, ensure_ascii=False, allow_nan=False) + "\n").encode()


def validate_mission(data: Any, file: str) -> Mission:
    """Validate a plain-data mission, turning pydantic errors into located problems."""
    if not isinstance(data, dict):
        raise MissionError.single(
            file, "document", "", f"a mission is a JSON object, not {type(data).__name__}"
        )
    try:
        return Mission.model_validate(data)
    except ValidationError as exc:
        raise MissionError(problems_from_validation(exc, file, data)) from exc


def problem(file: str, item: str, field: str, message: str) -> Problem:
    """Build one problem (a short alias used by the importers)."""
    return Problem(file, item, field, message)


def slug_id(text: str | None, fallback: str) -> str:
    """Turn a free-text name into a valid item id (letters, digits, ``_.:-``), else fallback."""
    slug = re.sub(r"[^A-Za-z0-9_.:-]+", "-", (text or "").strip()).strip("-")[:64]
    return slug or fallback


def check_latlon(lat: float, lon: float, file: str, item: str, field: str) -> None:
    """Refuse a position outside WGS84 ranges, naming where it is in the source file.

    The model checks ranges too, but names the model's item (``routes[0] waypoints[3]``);
    an importer knows the source's own item (``mission.items[7]``, ``line 9``).
    """
    if not -90.0 <= lat <= 90.0:
        raise MissionError.single(file, item, field, f"latitude {lat!r} is outside -90..90")
    if not -180.0 <= lon <= 180.0:
        raise MissionError.single(file, item, field, f"longitude {lon!r} is outside -180..180")


def list_member(doc: dict[str, Any], key: str, file: str, item: str) -> list[Any]:
    """Return ``doc[key]`` when it is a list (absent or null: empty), else refuse it."""
    value = doc.get(key)
    if value is None:
        return []
    if not isinstance(value, list):
        raise MissionError.single(file, item, key, f"expected a list, got {type(value).__name__}")
    return value
