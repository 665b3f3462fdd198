"""Map a mission to the three MAVLink mission lists and back: route, fence, rally.

The route's items are the ones the ``.plan`` and WPL exports write (speed, waypoints with their
pauses, scans as turns in place; :mod:`weed_core.mission.formats._mavlink`), so a file and a
link carry the same route. The geofence is one inclusion polygon
(FENCE_POLYGON_VERTEX_INCLUSION, param 1 = vertex count), no-go areas and polygon obstacles are
exclusion polygons (..._EXCLUSION), rally points RALLY_POINT items.

Conventions. ArduPilot keeps home as item 0 of the mission list and overwrites whatever is
sent there, so an upload to ArduPilot sends the origin as item 0 and a download reads item 0 as
the origin. PX4 (and the MAVLink mission protocol as specified) has no home item: item 0 is the
first command, and a download takes the first waypoint as the origin, noted in the change list.

A MAVLink mission holds one route: backup routes cannot travel in it. They stay in the planner
and the change list says so (as the file exports do).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Final, Literal

import numpy as np

from weed_core.mission.errors import MissionError
from weed_core.mission.formats._common import (
    Change,
    changed,
    dropped,
    interpreted,
    validate_mission,
)
from weed_core.mission.formats._mavlink import MavItem, items_to_route, route_to_items
from weed_core.mission.model import FORMAT_NAME, FORMAT_VERSION, LatLon, Mission

MissionType = Literal["mission", "fence", "rally"]
MISSION_TYPES: Final[dict[MissionType, int]] = {"mission": 0, "fence": 1, "rally": 2}
Convention = Literal["ardupilot", "px4"]

NAV_WAYPOINT: Final = 16
FENCE_INCLUSION: Final = 5001
FENCE_EXCLUSION: Final = 5002
FENCE_CIRCLE_INCLUSION: Final = 5003
FENCE_CIRCLE_EXCLUSION: Final = 5004
RALLY_POINT: Final = 5100
FRAME_GLOBAL: Final = 0
FRAME_GLOBAL_RELATIVE_ALT: Final = 3
_GLOBAL_FRAMES: Final = {0, 3, 5, 6, 10, 11}
_E7: Final = 1e7  # MISSION_ITEM_INT carries degrees x 1e7


@dataclass(frozen=True)
class WireItem:
    """One MISSION_ITEM_INT: params 1-4 (NaN allowed), x/y in degrees x 1e7, z in metres."""

    seq: int
    frame: int
    command: int
    params: tuple[float, float, float, float]
    x: int
    y: int
    z: float
    mission_type: int
    autocontinue: int = 1


@dataclass(frozen=True)
class WirePlan:
    """What an upload sends and a download receives: the three lists, in order."""

    mission: tuple[WireItem, ...] = ()
    fence: tuple[WireItem, ...] = ()
    rally: tuple[WireItem, ...] = ()

    def of(self, kind: MissionType) -> tuple[WireItem, ...]:
        """Return the list of one mission type."""
        return {"mission": self.mission, "fence": self.fence, "rally": self.rally}[kind]


def f32(value: float | None) -> float:
    """Return ``value`` as the wire carries it: float32, written shortest (1.2, not 1.2000000476).

    None stands for NaN (MAVLink's "unset").
    """
    if value is None or math.isnan(value):
        return math.nan
    return float(str(np.float32(value)))


def _wire(seq: int, item: MavItem, mission_type: int) -> WireItem:
    p = item.params
    has_position = item.frame in _GLOBAL_FRAMES
    x = round(float(p[4] or 0.0) * _E7) if has_position else 0
    y = round(float(p[5] or 0.0) * _E7) if has_position else 0
    params = (f32(p[0]), f32(p[1]), f32(p[2]), f32(p[3]))
    return WireItem(seq, item.frame, item.command, params, x, y, f32(p[6] or 0.0), mission_type)


def _point_item(seq: int, command: int, frame: int, p1: float, at: LatLon, kind: int) -> WireItem:
    x, y = round(at.lat * _E7), round(at.lon * _E7)
    return WireItem(seq, frame, command, (p1, 0.0, 0.0, 0.0), x, y, 0.0, kind)


def mission_to_wire(mission: Mission, convention: Convention) -> tuple[WirePlan, list[Change]]:
    """Build the three lists for ``mission``; return them with what the vehicle will not get."""
    lost: list[Change] = []
    route = route_to_items(mission, lost)
    items: list[WireItem] = []
    if convention == "ardupilot":
        home = MavItem("home", NAV_WAYPOINT, FRAME_GLOBAL, (0, 0, 0, 0, *_ll(mission.origin), 0))
        items.append(_wire(0, home, 0))
    items += [_wire(len(items) + k, item, 0) for k, item in enumerate(route)]
    fence: list[WireItem] = []
    polygons: list[tuple[int, tuple[LatLon, ...]]] = []
    if mission.geofence is not None:
        polygons.append((FENCE_INCLUSION, mission.geofence.points))
    polygons += [(FENCE_EXCLUSION, area.points) for area in mission.nogo]
    solid = [ob for ob in mission.obstacles if ob.shape == "polygon"]
    polygons += [(FENCE_EXCLUSION, ob.points) for ob in solid]
    for command, points in polygons:
        for point in points:
            fence.append(_point_item(len(fence), command, FRAME_GLOBAL, len(points), point, 1))
    rally = [
        _point_item(k, RALLY_POINT, FRAME_GLOBAL_RELATIVE_ALT, 0.0, p, 2)
        for k, p in enumerate(mission.rally_points)
    ]
    if solid:
        lost.append(changed("fence", f"{len(solid)} obstacle(s) sent as exclusion fences"))
    if len(mission.obstacles) > len(solid):
        lost.append(dropped(f"{len(mission.obstacles) - len(solid)} line obstacle(s)"))
    if any(a.name for a in mission.nogo):
        lost.append(dropped("no-go area names and ids"))
    if convention == "ardupilot":
        lost.append(changed("mission[0]", "the origin sent as home (ArduPilot's item 0)"))
    return WirePlan(tuple(items), tuple(fence), tuple(rally)), lost


def _ll(p: LatLon) -> tuple[float, float]:
    return p.lat, p.lon


def _latlon(item: WireItem, label: str) -> dict[str, float]:
    lat, lon = item.x / _E7, item.y / _E7
    if not (-90 <= lat <= 90 and -180 <= lon <= 180):
        raise MissionError.single("vehicle", label, "x, y", f"{lat:g}, {lon:g} is off the globe")
    return {"lat": lat, "lon": lon}


def _mav_item(item: WireItem, label: str) -> MavItem:
    lat, lon = item.x / _E7, item.y / _E7
    p = tuple(None if math.isnan(v) else v for v in item.params)
    return MavItem(label, item.command, item.frame, (*p, lat, lon, item.z))


def _fence_areas(
    fence: tuple[WireItem, ...], notes: list[Change]
) -> tuple[list[list[dict[str, float]]], list[list[dict[str, float]]]]:
    """Group fence vertices into polygons: (inclusion, exclusion)."""
    inclusion: list[list[dict[str, float]]] = []
    exclusion: list[list[dict[str, float]]] = []
    k = 0
    while k < len(fence):
        item = fence[k]
        label = f"fence[{k}]"
        if item.command not in (FENCE_INCLUSION, FENCE_EXCLUSION):
            what = "circle" if item.command in (5003, 5004) else f"command {item.command}"
            notes.append(dropped(f"a fence {what} (not a polygon) is not read", label))
            k += 1
            continue
        count = int(item.params[0]) if math.isfinite(item.params[0]) else 0
        run = fence[k : k + count]
        if count < 3 or len(run) < count or any(v.command != item.command for v in run):
            raise MissionError.single(
                "vehicle", label, "param1", f"a polygon of {count} vertices is not complete"
            )
        points = [_latlon(v, f"fence[{k + j}]") for j, v in enumerate(run)]
        (inclusion if item.command == FENCE_INCLUSION else exclusion).append(points)
        k += count
    return inclusion, exclusion


def wire_to_mission(plan: WirePlan, convention: Convention, notes: list[Change]) -> Mission:
    """Build a new mission from what a vehicle holds; ``notes`` receives the change list."""
    items = list(plan.mission)
    origin: dict[str, float] | None = None
    if convention == "ardupilot" and items:
        origin = _latlon(items.pop(0), "mission[0]")
        notes.append(interpreted("mission[0]", "home (ArduPilot's item 0) taken as the origin"))
    offset = len(plan.mission) - len(items)
    mav = [_mav_item(it, f"mission[{k + offset}]") for k, it in enumerate(items)]
    route = items_to_route(mav, "vehicle", notes)
    if origin is None:
        origin = {k: route["waypoints"][0][k] for k in ("lat", "lon")}
        notes.append(interpreted("mission", "no home item (PX4): the first waypoint is home"))
    inclusion, exclusion = _fence_areas(plan.fence, notes)
    doc: dict[str, Any] = {
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION,
        "name": "downloaded from the vehicle",
        "origin": origin,
        "routes": [route],
        "nogo": [{"id": f"fence-exclusion-{i}", "points": p} for i, p in enumerate(exclusion)],
    }
    if inclusion:
        doc["geofence"] = {"points": inclusion[0]}
        for _ in inclusion[1:]:
            notes.append(dropped("a further inclusion fence (the mission has one geofence)"))
    rally = []
    for k, item in enumerate(plan.rally):
        if item.command != RALLY_POINT:
            notes.append(dropped(f"command {item.command} in the rally list", f"rally[{k}]"))
            continue
        rally.append(_latlon(item, f"rally[{k}]"))
    if rally:
        doc["rally_points"] = rally
    return validate_mission(doc, "vehicle")
