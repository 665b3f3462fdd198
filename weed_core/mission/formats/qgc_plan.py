"""QGroundControl ``.plan`` files (JSON): mission items, geofence and rally points.

Reading: NAV_WAYPOINT, SPLINE_WAYPOINT and LOITER_TIME become waypoints (param 1 = pause),
DO_CHANGE_SPEED sets the speed from the previous waypoint on (or the route's speed before the
first one), survey and corridor ComplexItems are expanded to the waypoints QGC generated for
them, inclusion polygons and circles become the geofence (a circle as a 36-gon), exclusion ones
no-go areas, rally points the mission's rally points. Writing produces a rover plan QGC loads
(ArduPilot, MAV_TYPE_GROUND_ROVER) with the primary route, the geofence, no-go areas and
polygon obstacles as exclusion polygons, and the rally points.

QGC writes ``cruiseSpeed`` 15 and ``hoverSpeed`` 5 (air-vehicle numbers) into every plan. They
are defaults for QGC's time estimate, not commands: ``cruiseSpeed`` becomes the route's speed
when no DO_CHANGE_SPEED comes first, clamped to the robot's maximum with a note; ``hoverSpeed``
is for multirotors and noted as unused. Older item layouts load too: four ``params`` plus a
``coordinate``, and the oldest ``param1``..``param4`` keys (``type: "missionItem"``); a
``plannedHomePosition`` written as an item with a ``coordinate``. Problems the model finds
after reading are named by their place in the plan (``mission.items[3]``), not the model's.
"""

from __future__ import annotations

import re
from typing import Any

from weed_core.mission.errors import MissionError, Problem
from weed_core.mission.formats._common import (
    Change,
    ExportResult,
    ImportOptions,
    changed,
    check_latlon,
    dropped,
    dump_json,
    interpreted,
    validate_mission,
)
from weed_core.mission.formats._jsonc import parse_json_with_comments
from weed_core.mission.formats._mavlink import (
    MavItem,
    clamp_speed,
    items_to_route,
    profile_of,
    route_speed_mps,
    route_to_items,
)
from weed_core.mission.formats._partial import placeholder_route
from weed_core.mission.formats._qgc_items import (
    complex_items,
    fences,
    is_number,
    latlon_list,
    simple_item,
)
from weed_core.mission.formats._qgc_legacy import (
    as_plan,
    is_legacy_mission,
    relabel_error,
    relabel_notes,
)
from weed_core.mission.model import FORMAT_NAME, FORMAT_VERSION, LatLon, Mission

MEDIA_TYPE = "application/vnd.qgroundcontrol.plan+json"
FIRMWARE_ARDUPILOT = 3
VEHICLE_GROUND_ROVER = 10


def _home(mission: dict[str, Any], file: str) -> dict[str, float] | None:
    """Read ``plannedHomePosition``: [lat, lon, alt], or an older item with a ``coordinate``."""
    home = mission.get("plannedHomePosition")
    if isinstance(home, dict):
        home = home.get("coordinate")
    if home is None:
        return None
    if not (isinstance(home, list) and len(home) >= 2 and all(map(is_number, home[:2]))):
        raise MissionError.single(
            file, "mission", "plannedHomePosition", "expected [latitude, longitude, altitude]"
        )
    check_latlon(float(home[0]), float(home[1]), file, "mission", "plannedHomePosition")
    return {"lat": float(home[0]), "lon": float(home[1])}


def _plan_speeds(mission: dict[str, Any], route: dict[str, Any], notes: list[Change]) -> None:
    """Take ``cruiseSpeed`` as the route's default speed; note what ``hoverSpeed`` is."""
    cruise: Any = mission.get("cruiseSpeed")
    where = "mission.cruiseSpeed"
    if cruise is not None and (not is_number(cruise) or cruise <= 0):
        notes.append(dropped(f"{str(cruise)[:30]!r} is not a positive speed; ignored", where))
    elif cruise is not None and "speed" in route:
        notes.append(
            dropped("not used: a DO_CHANGE_SPEED before the first waypoint sets it", where)
        )
    elif cruise is not None:
        speed = clamp_speed(float(cruise), where, notes)
        route["speed"] = profile_of(speed)
        if speed == cruise:
            notes.append(interpreted(where, f"{cruise:g} m/s taken as the route's speed"))
    if mission.get("hoverSpeed") is not None:
        notes.append(
            dropped("a multirotor's speed; a ground robot does not use it", "mission.hoverSpeed")
        )


def _vehicle_notes(mission: dict[str, Any], notes: list[Change]) -> None:
    """Note a vehicle that is not a rover, and a firmware the writer will not keep."""
    firmware, vehicle = mission.get("firmwareType"), mission.get("vehicleType")
    if vehicle is not None and vehicle != VEHICLE_GROUND_ROVER:
        notes.append(
            interpreted(
                "mission.vehicleType",
                f"vehicle type {vehicle!r} is not a ground rover (10); read as a ground route",
            )
        )
    if firmware is not None and firmware != FIRMWARE_ARDUPILOT:
        notes.append(
            changed("mission.firmwareType", f"{firmware!r} is written back as 3 (ArduPilot)")
        )


def read_plan(
    doc: Any, file: str, notes: list[Change], sources: dict[str, str] | None = None
) -> dict[str, Any]:
    """Build the plain-data mission of a parsed ``.plan`` document.

    ``sources``, when given, maps model items (``waypoints[3]``, ``geofence``, ``nogo[0]``)
    to their place in the plan, for naming later problems.
    """
    sources = sources if sources is not None else {}
    if not isinstance(doc, dict) or doc.get("fileType") != "Plan":
        raise MissionError.single(file, "document", "fileType", 'a QGC plan has fileType "Plan"')
    mission = doc.get("mission")
    if not isinstance(mission, dict):
        raise MissionError.single(file, "document", "mission", "missing mission section")
    if mission.get("version", 2) != 2:
        raise MissionError.single(file, "mission", "version", "only mission version 2 is read")
    raw_items = mission.get("items")
    if not isinstance(raw_items, list):
        raise MissionError.single(file, "mission", "items", "expected a list")
    items: list[MavItem] = []
    for i, raw in enumerate(raw_items):
        label = f"mission.items[{i}]"
        if isinstance(raw, dict) and raw.get("type") == "ComplexItem":
            items.extend(complex_items(raw, file, label, notes))
        else:
            items.append(simple_item(raw, file, label))
    origins: list[MavItem] = []
    origin = _home(mission, file)
    home = (origin["lat"], origin["lon"]) if origin is not None else None
    # 0, 0 is "here" to ArduPilot only; PX4 (12) flies to it, so such a plan is refused.
    ardupilot = mission.get("firmwareType", FIRMWARE_ARDUPILOT) != 12
    # A plan of fences only (QGC's Fence tab saves one): its areas and a placeholder route.
    fence_only = not raw_items and _has_fence(doc)
    route = None
    if not fence_only:
        route = items_to_route(
            items, file, notes, sources=origins, home=home, zero_is_here=ardupilot
        )
    for k, item in enumerate(origins):
        sources[f"waypoints[{k}]"] = item.label
    if route is not None:
        _plan_speeds(mission, route, notes)
    _vehicle_notes(mission, notes)
    if origin is None and route is not None:
        origin = {"lat": route["waypoints"][0]["lat"], "lon": route["waypoints"][0]["lon"]}
        notes.append(
            interpreted("mission.plannedHomePosition", "missing: the first waypoint is home")
        )
    inclusion, exclusion = fences(doc.get("geoFence"), file, notes)
    out: dict[str, Any] = {
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION,
        "origin": origin,
        "routes": [route] if route is not None else [],
        "nogo": [
            {"id": f"fence-exclusion-{i}", "points": pts} for i, (_, pts) in enumerate(exclusion)
        ],
    }
    for i, (label, _) in enumerate(exclusion):
        sources[f"nogo[{i}]"] = label
    if inclusion:
        sources["geofence"] = inclusion[0][0]
        out["geofence"] = {"points": inclusion[0][1]}
        for label, _ in inclusion[1:]:
            notes.append(dropped("a further inclusion area (the mission has one geofence)", label))
    rally = doc.get("rallyPoints")
    if isinstance(rally, dict) and rally.get("version", 2) == 2:
        out["rally_points"] = latlon_list(rally.get("points") or [], file, "rallyPoints.points")
    elif isinstance(rally, dict):
        notes.append(dropped("rally points of a version other than 2 (as QGC does)", "rallyPoints"))
    if _has_altitude(mission, doc):
        notes.append(
            dropped("altitudes (home, items, rally points): the robot drives on the ground")
        )
    if placeholder_route(out, notes) and origin is None:
        out["origin"] = dict(out["routes"][0]["waypoints"][0])
    return out


def _has_fence(doc: dict[str, Any]) -> bool:
    """Tell whether a plan has any fence polygon or circle."""
    fence = doc.get("geoFence")
    return isinstance(fence, dict) and bool(fence.get("polygons") or fence.get("circles"))


def _has_altitude(mission: dict[str, Any], doc: dict[str, Any]) -> bool:
    """Tell whether home or a rally point has an altitude (the reader drops them)."""
    home = mission.get("plannedHomePosition")
    if isinstance(home, list) and len(home) >= 3 and is_number(home[2]) and home[2] != 0:
        return True
    rally = doc.get("rallyPoints")
    points = rally.get("points") if isinstance(rally, dict) else None
    return isinstance(points, list) and any(
        isinstance(p, list) and len(p) >= 3 and is_number(p[2]) and p[2] != 0 for p in points
    )


_MODEL_ITEM = re.compile(r"^routes\[0\](?: '[^']*')? waypoints\[(?P<k>\d+)\]")
_MODEL_AREA = re.compile(r"^(?P<key>nogo\[\d+\]|geofence)")
_PARAM_OF_FIELD = {
    "pause_s": "params[0] (hold time)",
    "speed_mps": "DO_CHANGE_SPEED params[1]",
    "lat": "params[4] (latitude)",
    "lon": "params[5] (longitude)",
}


def _relabel(problem: Problem, sources: dict[str, str]) -> Problem:
    """Name a problem the model found by its place in the plan, in QGC's words."""
    match = _MODEL_ITEM.match(problem.item)
    if match and f"waypoints[{match['k']}]" in sources:
        field = _PARAM_OF_FIELD.get(problem.field, problem.field)
        return Problem(problem.file, sources[f"waypoints[{match['k']}]"], field, problem.message)
    area = _MODEL_AREA.match(problem.item)
    if area and area["key"] in sources:
        return Problem(problem.file, sources[area["key"]], "polygon", problem.message)
    if problem.item.startswith("rally_points"):
        return Problem(
            problem.file,
            problem.item.replace("rally_points", "rallyPoints.points"),
            "",
            problem.message,
        )
    if problem.item == "routes[0] 'primary'" and problem.field == "speed":
        return Problem(problem.file, "mission", "cruiseSpeed", problem.message)
    return problem


def read(
    data: bytes,
    file: str,
    notes: list[Change] | None = None,
    options: ImportOptions | None = None,
) -> Mission:
    """Read a QGroundControl plan (comments allowed, as MAVSDK's importer allows them)."""
    notes = notes if notes is not None else []
    doc = parse_json_with_comments(data, file, notes)
    if is_legacy_mission(doc):  # QGC's older .mission: the plan's mission part alone
        start = len(notes)
        try:
            return _read_plan_doc(as_plan(doc, file, notes), file, notes)
        except MissionError as exc:
            raise relabel_error(exc) from exc
        finally:
            relabel_notes(notes, start)
    return _read_plan_doc(doc, file, notes)


def _read_plan_doc(doc: Any, file: str, notes: list[Change]) -> Mission:
    sources: dict[str, str] = {}
    plain = read_plan(doc, file, notes, sources)
    try:
        return validate_mission(plain, file)
    except MissionError as exc:
        raise MissionError([_relabel(p, sources) for p in exc.problems]) from exc


def _simple_json(item: MavItem, seq: int) -> dict[str, Any]:
    out: dict[str, Any] = {
        "autoContinue": True,
        "command": item.command,
        "doJumpId": seq,
        "frame": item.frame,
        "params": list(item.params),
        "type": "SimpleItem",
    }
    if item.frame != 2:  # only commands with a position carry an altitude
        out.update({"AMSLAltAboveTerrain": None, "Altitude": 0, "AltitudeMode": 1})
    return out


def _polygon(points: tuple[LatLon, ...], inclusion: bool) -> dict[str, Any]:
    ring = [[p.lat, p.lon] for p in points]
    area2 = sum(
        ring[i][1] * ring[(i + 1) % len(ring)][0] - ring[(i + 1) % len(ring)][1] * ring[i][0]
        for i in range(len(ring))
    )
    if area2 > 0:  # QGC asks for clockwise rings (in lon/lat, negative area)
        ring = [ring[0], *reversed(ring[1:])]
    return {"inclusion": inclusion, "polygon": ring, "version": 1}


def write(mission: Mission) -> ExportResult:
    """Write a rover plan of the primary route, fences and rally points."""
    lost: list[Change] = []
    items = route_to_items(mission, lost)
    polygons = []
    if mission.geofence is not None:
        polygons.append(_polygon(mission.geofence.points, True))
    polygons += [_polygon(area.points, False) for area in mission.nogo]
    solid = [ob for ob in mission.obstacles if ob.shape == "polygon"]
    polygons += [_polygon(ob.points, False) for ob in solid]
    if solid:
        lost.append(
            changed(
                "geoFence.polygons",
                f"{len(solid)} obstacle(s) written as exclusion fences (read back as no-go areas)",
            )
        )
    lines = len(mission.obstacles) - len(solid)
    if lines:
        lost.append(dropped(f"{lines} line obstacle(s) (a fence polygon needs an area)"))
    if any(a.name for a in mission.nogo):
        lost.append(dropped("no-go area names and ids"))
    lost.append(
        changed(
            "mission",
            "written for an ArduPilot ground rover (firmwareType 3, vehicleType 10), "
            "altitudes 0 relative to home",
        )
    )
    doc = {
        "fileType": "Plan",
        "geoFence": {"circles": [], "polygons": polygons, "version": 2},
        "groundStation": "weed",
        "mission": {
            "cruiseSpeed": route_speed_mps(mission, mission.primary),
            "firmwareType": FIRMWARE_ARDUPILOT,
            "globalPlanAltitudeMode": 1,
            "hoverSpeed": 5,
            "items": [_simple_json(item, seq) for seq, item in enumerate(items, start=1)],
            "plannedHomePosition": [mission.origin.lat, mission.origin.lon, 0],
            "vehicleType": VEHICLE_GROUND_ROVER,
            "version": 2,
        },
        "rallyPoints": {"points": [[p.lat, p.lon, 0] for p in mission.rally_points], "version": 2},
        "version": 1,
    }
    return ExportResult(dump_json(doc), MEDIA_TYPE, ".plan", lost)
