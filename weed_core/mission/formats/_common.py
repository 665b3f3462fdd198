"""Pieces every format shares: the export result, strict JSON, limits and validation at the edge."""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass, field
from typing import Any, Final

from pydantic import ValidationError

from weed_core.mission.errors import MissionError, Problem, problems_from_validation
from weed_core.mission.model import Mission

MAX_FILE_BYTES: Final = 20 * 1024 * 1024  # refused before parsing
MAX_JSON_DEPTH: Final = 64  # a mission needs about 8 levels; deeper is hostile or broken
MAX_KMZ_UNCOMPRESSED_BYTES: Final = 50 * 1024 * 1024
MAX_KMZ_RATIO: Final = 100  # uncompressed / compressed, per member
MAX_KMZ_MEMBERS: Final = 1000


@dataclass(frozen=True)
class ExportResult:
    """An exported mission: the bytes, their media type, the file extension, what was lost."""

    data: bytes
    media_type: str
    extension: str
    dropped: list[str] = field(default_factory=list)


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


def _finite_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(f"{text} overflows to infinity")
    return value


def _depth(text: str) -> int:
    """Return the deepest bracket nesting, ignoring brackets inside strings."""
    depth = deepest = 0
    in_string = escaped = False
    for ch in text:
        if in_string:
            if escaped:
                escaped = False
            elif ch == "\\":
                escaped = True
            elif ch == '"':
                in_string = False
        elif ch == '"':
            in_string = True
        elif ch in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif ch in "]}":
            depth -= 1
    return deepest


def parse_json(data: bytes, file: str) -> Any:
    """Parse strict JSON: no NaN or Infinity, no overflowing numbers, bounded nesting."""
    check_size(data, file)
    text = decode_text(data, file)
    depth = _depth(text)
    if depth > MAX_JSON_DEPTH:
        raise MissionError.single(
            file, "document", "", f"nested {depth} levels deep; the limit is {MAX_JSON_DEPTH}"
        )
    try:
        return json.loads(text, parse_constant=_refuse_constant, parse_float=_finite_float)
    except json.JSONDecodeError as exc:
        raise MissionError.single(
            file, "document", "", f"not valid JSON: {exc.msg} at line {exc.lineno} col {exc.colno}"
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
