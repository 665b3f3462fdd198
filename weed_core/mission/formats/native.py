"""The native ``*.mission.json`` format: the model as JSON, with format name, version, migrations.

Version 1 is the model itself (``Mission.model_dump``). Version 0 was the draft layout used
before the model existed; :func:`migrate_v0` turns it into version 1 on read, so old files keep
loading. A file from a newer version than this program knows is refused with a clear message.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from weed_core.mission.errors import MissionError
from weed_core.mission.formats._common import (
    Change,
    ExportResult,
    ImportOptions,
    dump_json,
    list_member,
    parse_json,
    slug_id,
    validate_mission,
)
from weed_core.mission.formats._scans import attach_scan
from weed_core.mission.model import FORMAT_NAME, FORMAT_VERSION, Mission

MEDIA_TYPE = "application/vnd.weed.mission+json"
_V0_KINDS = {"house": "building", "car": "vehicle", "bush": "vegetation", "shrub": "vegetation"}


def _pairs(value: Any, file: str, item: str, field: str) -> list[tuple[float, float, list[Any]]]:
    if not isinstance(value, list):
        raise MissionError.single(file, item, field, "expected a list of [lat, lon] pairs")
    out = []
    for i, pair in enumerate(value):
        if not (isinstance(pair, list) and len(pair) >= 2):
            raise MissionError.single(file, f"{item} {field}[{i}]", "", "expected [lat, lon]")
        lat, lon = pair[0], pair[1]
        if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in (lat, lon)):
            raise MissionError.single(file, f"{item} {field}[{i}]", "", "lat and lon are numbers")
        out.append((float(lat), float(lon), pair[2:]))
    return out


def migrate_v0(doc: dict[str, Any], file: str) -> dict[str, Any]:
    """Convert the version-0 draft layout to version 1.

    Version 0 had ``home: [lat, lon]``; routes with ``points: [[lat, lon(, pause_s)], ...]``
    and ``speed``; a top-level ``scan_points`` list (``lat``, ``lon``, ``sweep_deg``,
    ``rate_deg_s``) that applied to the first route; obstacles as ``{type, polygon}``; ``nogo``
    as bare rings; ``time_budget_s`` at the top.
    """
    home = doc.get("home")
    if not (isinstance(home, list) and len(home) == 2):
        raise MissionError.single(file, "mission", "home", "version 0 needs home: [lat, lon]")
    routes: list[dict[str, Any]] = []
    for r, route in enumerate(list_member(doc, "routes", file, "mission")):
        item = f"routes[{r}]"
        if not isinstance(route, dict):
            raise MissionError.single(file, item, "", "expected an object")
        waypoints = []
        for lat, lon, rest in _pairs(route.get("points"), file, item, "points"):
            wp: dict[str, Any] = {"lat": lat, "lon": lon}
            if rest:
                wp["pause_s"] = rest[0]
            waypoints.append(wp)
        name = str(route.get("name") or "")
        out: dict[str, Any] = {
            "id": slug_id(name, f"route-{r}"),
            "name": name,
            "waypoints": waypoints,
        }
        if "speed" in route:
            out["speed"] = route["speed"]
        routes.append(out)
    for s, scan in enumerate(list_member(doc, "scan_points", file, "mission")):
        if not (isinstance(scan, dict) and routes):
            raise MissionError.single(
                file, f"scan_points[{s}]", "", "expected an object on a route"
            )
        fields = {k: scan[k] for k in ("sweep_deg", "rate_deg_s") if k in scan}
        lat, lon, _ = _pairs([[scan.get("lat"), scan.get("lon")]], file, f"scan_points[{s}]", "")[0]
        attach_scan(routes[0]["waypoints"], lat, lon, fields)
    obstacles = []
    for o, obstacle in enumerate(list_member(doc, "obstacles", file, "mission")):
        if not isinstance(obstacle, dict):
            raise MissionError.single(file, f"obstacles[{o}]", "", "expected an object")
        ring = _pairs(obstacle.get("polygon"), file, f"obstacles[{o}]", "polygon")
        kind = str(obstacle.get("type", "other"))
        obstacles.append(
            {
                "id": f"obstacle-{o}",
                "kind": _V0_KINDS.get(kind, kind),
                "points": [{"lat": lat, "lon": lon} for lat, lon, _ in ring],
            }
        )
    nogo = [
        {
            "id": f"nogo-{n}",
            "points": [{"lat": a, "lon": b} for a, b, _ in _pairs(ring, file, f"nogo[{n}]", "")],
        }
        for n, ring in enumerate(list_member(doc, "nogo", file, "mission"))
    ]
    v1: dict[str, Any] = {
        "format": FORMAT_NAME,
        "version": 1,
        "name": doc.get("name", "untitled"),
        "origin": {"lat": home[0], "lon": home[1]},
        "routes": routes,
        "obstacles": obstacles,
        "nogo": nogo,
    }
    if "description" in doc:
        v1["description"] = doc["description"]
    if "time_budget_s" in doc:
        v1["settings"] = {"time_budget_s": doc["time_budget_s"]}
    return v1


# version -> function turning a document of that version into the next one
MIGRATIONS: dict[int, Callable[[dict[str, Any], str], dict[str, Any]]] = {0: migrate_v0}


def migrate(doc: dict[str, Any], file: str) -> dict[str, Any]:
    """Bring a native document up to :data:`FORMAT_VERSION`, one version at a time."""
    fmt = doc.get("format", FORMAT_NAME)
    if fmt != FORMAT_NAME:
        raise MissionError.single(
            file, "mission", "format", f"expected {FORMAT_NAME!r}, got {str(fmt)[:40]!r}"
        )
    version = doc.get("version", FORMAT_VERSION)
    if not isinstance(version, int) or isinstance(version, bool):
        raise MissionError.single(file, "mission", "version", "must be an integer")
    if version > FORMAT_VERSION:
        raise MissionError.single(
            file,
            "mission",
            "version",
            f"version {version} is newer than this program reads ({FORMAT_VERSION}); upgrade weed",
        )
    while version < FORMAT_VERSION:
        step = MIGRATIONS.get(version)
        if step is None:
            raise MissionError.single(
                file, "mission", "version", f"no migration from version {version}"
            )
        doc = step(doc, file)
        version += 1
        doc["version"] = version
    return doc


def read(
    data: bytes,
    file: str,
    notes: list[Change] | None = None,
    options: ImportOptions | None = None,
) -> Mission:
    """Read a native mission (any known version); nothing is ever ignored, so no notes."""
    doc = parse_json(data, file)
    if not isinstance(doc, dict):
        raise MissionError.single(file, "document", "", "a mission is a JSON object")
    return validate_mission(migrate(doc, file), file)


def to_dict(mission: Mission) -> dict[str, Any]:
    """Dump a mission as plain JSON data (version 1)."""
    return mission.model_dump(mode="json")


def write(mission: Mission) -> ExportResult:
    """Write a mission as native JSON; nothing is dropped."""
    return ExportResult(dump_json(to_dict(mission)), MEDIA_TYPE, ".mission.json", [])
