"""The service's view of missions: parse, check, estimate, import and export.

The file formats and planner checks live in ``weed_core.mission.formats`` and
``weed_core.mission.checks``; this module calls them and turns their results and errors into
JSON-ready dicts. Until those modules are installed, only the native JSON format is read and
written, and checks and estimates are reported as unavailable rather than as "no warnings".
"""

from __future__ import annotations

import dataclasses
import importlib
import json
from dataclasses import dataclass
from types import ModuleType
from typing import Any, Final

from pydantic import BaseModel, ValidationError

from app.errors import ApiError, problems_from_errors, summarize
from weed_core.mission import Mission

EXPORT_FORMATS: Final = ("json", "geojson", "plan", "waypoints", "gpx", "kml", "kmz")


def _optional(module: str) -> ModuleType | None:
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name is not None and module.startswith(exc.name):
            return None
        raise


def _plain(value: Any) -> Any:
    """Turn a pydantic model, dataclass or mapping into JSON-ready data."""
    if isinstance(value, BaseModel):
        return value.model_dump(mode="json")
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {k: _plain(v) for k, v in dataclasses.asdict(value).items()}
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


def mission_json(mission: Mission) -> dict[str, Any]:
    """The canonical native JSON of a mission."""
    return mission.model_dump(mode="json")


def checks_of(mission: Mission) -> dict[str, Any]:
    """Planner warnings: ``{"warnings": [{item, field, message, lat, lon}], "available"}``."""
    checks = _optional("weed_core.mission.checks")
    if checks is None:
        return {"warnings": [], "available": False}
    warnings = [_plain(w) for w in checks.check_mission(mission)]
    return {"warnings": warnings, "available": True}


def estimate_of(mission: Mission) -> dict[str, Any] | None:
    """Distance and time estimate against the budget (None until the checks module exists)."""
    checks = _optional("weed_core.mission.checks")
    if checks is None:
        return None
    result: dict[str, Any] = _plain(checks.estimate_mission(mission))
    return result


def problems_of_error(exc: Exception, filename: str) -> list[dict[str, Any]]:
    """Problems from a MissionError or a pydantic ValidationError."""
    if isinstance(exc, ValidationError):
        return problems_from_errors(exc.errors(), file=filename)
    problems = getattr(exc, "problems", None)
    if problems:
        out = []
        for p in problems:
            d = _plain(p)
            if not isinstance(d, dict):
                d = {"message": str(p)}
            d.setdefault("file", filename)
            d.setdefault("item", "")
            d.setdefault("field", "")
            d.setdefault("message", str(p))
            out.append(d)
        return out
    return [{"file": filename, "item": "", "field": "", "message": str(exc)}]


def _mission_error_type() -> type[Exception] | None:
    errors = _optional("weed_core.mission.errors")
    if errors is None:
        return None
    t: type[Exception] = errors.MissionError
    return t


def read_upload(data: bytes, filename: str) -> Mission:
    """Read a mission file in any supported format; ApiError 422 naming item and field."""
    formats = _optional("weed_core.mission.formats")
    mission_error = _mission_error_type()
    try:
        if formats is not None:
            mission: Mission = formats.read_mission(data, filename)
            return mission
        return _read_native(data, filename)
    except ValidationError as exc:
        problems = problems_of_error(exc, filename)
        raise ApiError(422, summarize(problems, filename), problems=problems) from exc
    except Exception as exc:
        if mission_error is not None and isinstance(exc, mission_error):
            problems = problems_of_error(exc, filename)
            raise ApiError(422, summarize(problems, filename), problems=problems) from exc
        raise


def _read_native(data: bytes, filename: str) -> Mission:
    lower = filename.lower()
    if not lower.endswith(".json"):
        raise ApiError(
            415,
            f"{filename}: only native mission JSON can be read until the formats module lands",
            problems=[{"file": filename, "item": "", "field": "", "message": "unsupported format"}],
        )
    try:
        obj = json.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        problems = [{"file": filename, "item": "", "field": "", "message": f"not JSON: {exc}"}]
        raise ApiError(400, summarize(problems, filename), problems=problems) from exc
    return Mission.model_validate(obj)


@dataclass(frozen=True)
class Export:
    """A mission written in one format."""

    data: bytes
    media_type: str
    extension: str
    dropped: list[str]


def export(mission: Mission, fmt: str) -> Export:
    """Write the mission in ``fmt``; ApiError 400 for an unknown format."""
    if fmt not in EXPORT_FORMATS:
        raise ApiError(
            400,
            f"unknown export format {fmt!r}; use one of {', '.join(EXPORT_FORMATS)}",
            formats=list(EXPORT_FORMATS),
        )
    formats = _optional("weed_core.mission.formats")
    if formats is None:
        if fmt != "json":
            raise ApiError(400, f"export to {fmt} is not available until the formats module lands")
        text = json.dumps(mission_json(mission), indent=2) + "\n"
        return Export(text.encode(), "application/json", ".mission.json", [])
    result = formats.write_mission(mission, fmt)
    data = result.data.encode() if isinstance(result.data, str) else bytes(result.data)
    ext = str(result.extension)
    return Export(
        data,
        str(result.media_type),
        ext if ext.startswith(".") else f".{ext}",
        [str(d) for d in (result.dropped or [])],
    )
