"""The service's view of missions: validate, check, estimate, import and export.

File formats live in ``weed_core.mission.formats`` and problems are located by
``weed_core.mission.errors``, so a mission posted as JSON and one uploaded as a file are
reported the same way. The planner checks (``weed_core.mission.checks``) are called when
installed; until then a response says ``available: false`` instead of claiming no warnings.
"""

from __future__ import annotations

import dataclasses
import importlib
from dataclasses import dataclass
from types import ModuleType
from typing import Any, Final

from pydantic import ValidationError

from app.errors import ApiError, summarize
from app.jsonsafe import json_safe
from weed_core.mission import Mission
from weed_core.mission.errors import MissionError, problems_from_validation
from weed_core.mission.formats import (
    FORMATS,
    ImportOptions,
    import_mission,
    mission_name_from_filename,
    write_mission,
)
from weed_core.mission.formats._common import PolygonRole
from weed_core.mission.formats.merge import merge_import

DEFAULT_NAME: Final = "untitled"  # the model's name of a mission that has none
MAX_NAME_CHARS: Final = 200  # the model's Name limit

EXPORT_FORMATS: Final = tuple(FORMATS)


def _checks_module() -> ModuleType | None:
    try:
        return importlib.import_module("weed_core.mission.checks")
    except ModuleNotFoundError as exc:
        if exc.name in ("weed_core.mission.checks",):
            return None
        raise


def plain(value: Any) -> Any:
    """Turn pydantic models, dataclasses, tuples and mappings into strict JSON data."""
    return json_safe(value)


def mission_json(mission: Mission) -> dict[str, Any]:
    """The canonical native JSON of a mission."""
    return mission.model_dump(mode="json")


def checks_of(mission: Mission) -> dict[str, Any]:
    """Planner warnings: ``{"warnings": [{item, field, message, lat, lon}], "available"}``."""
    checks = _checks_module()
    if checks is None:
        return {"warnings": [], "available": False}
    return {"warnings": plain(list(checks.check_mission(mission))), "available": True}


def estimate_of(mission: Mission) -> dict[str, Any] | None:
    """Distance and time estimate against the budget (None until the checks module exists)."""
    checks = _checks_module()
    if checks is None:
        return None
    result: dict[str, Any] = plain(checks.estimate_mission(mission))
    return result


def problem_dicts(exc: MissionError) -> list[dict[str, Any]]:
    """The problems of a MissionError as JSON."""
    return [dataclasses.asdict(p) for p in exc.problems]


def validation_problems(
    exc: ValidationError, data: Any, file: str = "body"
) -> list[dict[str, Any]]:
    """Problems of a mission that failed validation, located in ``data`` (the raw JSON)."""
    return [dataclasses.asdict(p) for p in problems_from_validation(exc, file, data)]


def validate_body(data: Any) -> Mission:
    """Validate posted mission JSON; ApiError 422 whose problems name item and field."""
    try:
        return Mission.model_validate(data)
    except ValidationError as exc:
        problems = validation_problems(exc, data)
        raise ApiError(422, summarize(problems, "mission"), problems=problems) from exc


@dataclass(frozen=True)
class Imported:
    """A mission read from an upload, with what the reader changed, dropped or interpreted."""

    mission: Mission
    format: str
    notes: list[str]  # each change as one line of text
    changes: list[dict[str, str]]  # the same list as objects: kind, where, message


def read_upload(
    data: bytes,
    filename: str,
    polygons: str = "obstacle",
    points: str = "route",
    into: dict[str, Any] | None = None,
) -> Imported:
    """Read a mission file in any supported format; ApiError 422 naming file, item, field.

    ``polygons``: what a polygon without a weed role becomes (``obstacle``, ``nogo`` or
    ``geofence``); ``points``: what a file of points only becomes (``route`` or ``poi``).
    ``into``: a stored mission (plain JSON) to merge the file's contents into instead of
    making a new mission (:mod:`weed_core.mission.formats.merge`).
    """
    roles: dict[str, PolygonRole] = {"nogo": "nogo", "geofence": "geofence"}
    options = ImportOptions(
        polygons=roles.get(polygons, "obstacle"), points="poi" if points == "poi" else "route"
    )
    try:
        result = import_mission(data, filename, options)
        if into is not None:
            result = merge_import(Mission.model_validate(into), result, filename)
    except MissionError as exc:
        problems = problem_dicts(exc)
        raise ApiError(422, summarize(problems, filename), problems=problems) from exc
    mission = result.mission
    if mission.name.strip() in ("", DEFAULT_NAME):
        # Most formats carry no mission name: the file's own name says more than "untitled".
        stem = mission_name_from_filename(filename)
        if stem:
            mission = mission.model_copy(update={"name": stem[:MAX_NAME_CHARS]})
    changes = [c.as_dict() for c in result.notes]
    return Imported(mission, result.format, [str(c) for c in result.notes], changes)


@dataclass(frozen=True)
class Export:
    """A mission written in one format."""

    data: bytes
    media_type: str
    extension: str
    dropped: list[str]


def export(mission: Mission, fmt: str) -> Export:
    """Write the mission in ``fmt``; ApiError 400 for an unknown format."""
    if fmt not in FORMATS:
        raise ApiError(
            400,
            f"unknown export format {fmt!r}; use one of {', '.join(EXPORT_FORMATS)}",
            formats=list(EXPORT_FORMATS),
        )
    result = write_mission(mission, fmt)
    ext = result.extension if result.extension.startswith(".") else f".{result.extension}"
    return Export(bytes(result.data), result.media_type, ext, [str(d) for d in result.dropped])
