"""Merge what a file holds into an existing mission (the user's other choice at import).

A file of areas (QGC's ``PolygonGood.kml``, a GeoJSON of no-go polygons) or of points is
usually meant for a mission the user already has. :func:`merge_import` adds everything the
import read to that mission: routes as further backups (the placeholder a file without
routes got is left out), obstacles, no-go areas, points of interest, rally points and the
simulator's world appended, a geofence replacing the mission's own. The mission's origin,
name, settings and existing items are kept; ids that clash get ``-2``, ``-3``...; every
choice joins the import's change list.
"""

from __future__ import annotations

from typing import Any

from pydantic import ValidationError

from weed_core.mission.errors import MissionError, problems_from_validation
from weed_core.mission.formats import ImportResult
from weed_core.mission.formats._common import Change, changed, interpreted, slug_id
from weed_core.mission.formats._partial import is_placeholder
from weed_core.mission.model import Mission

_GROUPS = ("obstacles", "nogo", "points_of_interest")
_WORLD = ("obstacles", "hazards", "targets")
_WORDS = {
    "obstacles": "known obstacle(s)",
    "nogo": "no-go area(s)",
    "points_of_interest": "point(s) of interest",
}


def _ids(doc: dict[str, Any]) -> set[str]:
    out = {str(r["id"]) for r in doc["routes"]}
    for key in _GROUPS:
        out |= {str(item["id"]) for item in doc[key]}
    for key in _WORLD:
        out |= {str(item["id"]) for item in doc["world"][key]}
    return out


def _take(item: dict[str, Any], used: set[str], group: str, notes: list[Change]) -> dict[str, Any]:
    """Give an incoming item an id the mission does not use yet (noting a rename)."""
    wanted = str(item["id"])
    candidate, n = wanted, 1
    while candidate in used:
        n += 1
        candidate = slug_id(f"{wanted}-{n}", f"{group}-{n}")
    used.add(candidate)
    if candidate != wanted:
        notes.append(
            changed(group, f"id {wanted!r} is used in the mission; merged as {candidate!r}")
        )
    return {**item, "id": candidate}


def merge_import(base: Mission, result: ImportResult, file: str) -> ImportResult:
    """Return ``result`` merged into ``base``: one mission, the import's notes plus the merge's.

    Raises MissionError when the merged mission breaks a limit (more than 32 routes, ...).
    """
    doc = base.model_dump(mode="json")
    incoming = result.mission.model_dump(mode="json")
    notes: list[Change] = []
    used = _ids(doc)
    taken: list[str] = []
    if not is_placeholder(result.notes):
        routes = [_take(r, used, "routes", notes) for r in incoming["routes"]]
        doc["routes"] = [*doc["routes"], *routes]
        if routes:
            taken.append(f"{len(routes)} route(s) as backups")
    for key in _GROUPS:
        items = [_take(item, used, key, notes) for item in incoming[key]]
        doc[key] = [*doc[key], *items]
        if items:
            taken.append(f"{len(items)} {_WORDS[key]}")
    for key in _WORLD:
        items = [_take(item, used, f"world.{key}", notes) for item in incoming["world"][key]]
        doc["world"][key] = [*doc["world"][key], *items]
        if items:
            taken.append(f"{len(items)} world {key}")
    if incoming["rally_points"]:
        doc["rally_points"] = [*doc["rally_points"], *incoming["rally_points"]]
        taken.append(f"{len(incoming['rally_points'])} rally point(s)")
    if incoming.get("geofence"):
        if doc.get("geofence"):
            notes.append(changed("geofence", "the file's geofence replaces the mission's"))
        doc["geofence"] = incoming["geofence"]
        taken.append("the geofence")
    summary = ", ".join(taken) if taken else "nothing (the file held nothing to add)"
    notes.insert(0, interpreted("", f"merged into mission {base.name!r}: {summary}"))
    try:
        merged = Mission.model_validate(doc)
    except ValidationError as exc:
        raise MissionError(problems_from_validation(exc, file, doc)) from exc
    kept = [c for c in result.notes if not is_placeholder([c])]
    return ImportResult(merged, result.format, [*kept, *notes])
