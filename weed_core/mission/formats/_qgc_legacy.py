"""QGroundControl's legacy ``.mission`` files (JSON, versions 1 and 2), read as plans.

Before ``.plan`` (QGC 3.2), QGC saved a mission alone as a ``.mission``: the object a plan
now holds under ``mission``, at the top level and without ``fileType``. Version 2 is exactly
that object (``firmwareType``, ``plannedHomePosition`` as [lat, lon, alt], ``items``);
version 1 (``"version": "1.0"``) named the firmware ``MAV_AUTOPILOT``, wrote home as an item
with a ``coordinate`` and kept surveys apart in ``complexItems``. QGC itself still loads both
(``MissionController::_loadJsonMissionFile``), so they are wrapped as a plan here and read by
the plan reader; the import report names the file's own keys (``items[3]``, not
``mission.items[3]``).
"""

from __future__ import annotations

from typing import Any

from weed_core.mission.errors import MissionError, Problem
from weed_core.mission.formats._common import Change, dropped, interpreted

_MARKERS = ("plannedHomePosition", "firmwareType", "MAV_AUTOPILOT")


def is_legacy_mission(doc: Any) -> bool:
    """Tell whether a parsed JSON document is a QGC ``.mission`` (no ``fileType``, top items)."""
    return (
        isinstance(doc, dict)
        and doc.get("fileType", "Mission") == "Mission"
        and "format" not in doc
        and isinstance(doc.get("items"), list)
        and any(key in doc for key in _MARKERS)
    )


def _version(doc: dict[str, Any], file: str) -> int:
    raw = doc.get("version", 1)
    try:
        version = int(float(raw)) if isinstance(raw, str) else raw
    except ValueError:
        version = raw
    if version not in (1, 2) or isinstance(version, bool):
        raise MissionError.single(
            file,
            "document",
            "version",
            f"a QGroundControl .mission of version {str(raw)[:20]!r}; QGC wrote versions 1 "
            "and 2 only",
        )
    return int(version)


def as_plan(doc: dict[str, Any], file: str, notes: list[Change]) -> dict[str, Any]:
    """Wrap a legacy ``.mission`` as the plan document QGC would save it as today."""
    version = _version(doc, file)
    mission = {k: v for k, v in doc.items() if k not in ("complexItems", "MAV_AUTOPILOT")}
    if "MAV_AUTOPILOT" in doc and "firmwareType" not in doc:
        mission["firmwareType"] = doc["MAV_AUTOPILOT"]
    complex_items = doc.get("complexItems")
    if isinstance(complex_items, list) and complex_items:
        notes.append(
            dropped(
                f"{len(complex_items)} survey(s) of a version-1 .mission (their transects were "
                "never saved; open and save the file in QGroundControl to expand them)",
                "complexItems",
            )
        )
    mission["version"] = 2
    notes.append(
        interpreted(
            "",
            f"a QGroundControl legacy .mission (version {version}), read as QGroundControl "
            "reads it: the mission part of a plan, without fence or rally points",
        )
    )
    return {
        "fileType": "Plan",
        "version": 1,
        "groundStation": doc.get("groundStation", ""),
        "mission": mission,
        "geoFence": {"version": 2, "polygons": [], "circles": []},
        "rallyPoints": {"version": 2, "points": []},
    }


def _own(where: str) -> str:
    """Name a place the plan reader found by the legacy file's own keys."""
    return where[len("mission.") :] if where.startswith("mission.") else where


def relabel_notes(notes: list[Change], start: int) -> None:
    """Rename the plan reader's notes from ``start`` on to the legacy file's keys."""
    for k in range(start, len(notes)):
        note = notes[k]
        notes[k] = Change(note.kind, _own(note.where), note.message)


def relabel_error(error: MissionError) -> MissionError:
    """Rename an error's problems to the legacy file's keys."""
    return MissionError([Problem(p.file, _own(p.item), p.field, p.message) for p in error.problems])
