"""Place points from formats that keep them apart from the route (GPX, KML, GeoJSON, v0).

A point never silently changes a route. It becomes a scan stop only when the file marks it as
a scan (GPX ``type="scan"``, our ``role`` ``scan``) or when it lies within :data:`ATTACH_M` of
the route; then it becomes the scan of a waypoint it sits on (within :data:`SNAP_M`), or a new
scanning waypoint inserted into the route's nearest leg, so the robot drives to where the
planner put the scan. Any other point is kept as a point of interest (shown, not driven to),
and the import report says so with its distance from the route.
"""

from __future__ import annotations

import math
from typing import Any, Literal

from weed_core.geo import LocalFrame, distance_m
from weed_core.mission.formats._common import Change, interpreted

SNAP_M = 1.0  # [m] a scan this close to a waypoint belongs to it
ATTACH_M = 10.0  # [m] an unmarked point this close to a route's path becomes a scan stop


def _segment_distance(
    p: tuple[float, float], a: tuple[float, float], b: tuple[float, float]
) -> float:
    ax, ay = a
    bx, by = b
    px, py = p
    dx, dy = bx - ax, by - ay
    length2 = dx * dx + dy * dy
    t = 0.0 if length2 == 0 else max(0.0, min(1.0, ((px - ax) * dx + (py - ay) * dy) / length2))
    return math.hypot(px - (ax + t * dx), py - (ay + t * dy))


def distance_to_route_m(waypoints: list[dict[str, Any]], lat: float, lon: float) -> float:
    """Return the distance from (lat, lon) to the path through ``waypoints``, metres."""
    frame = LocalFrame(lat, lon)  # centred on the point: accurate where it matters
    xy = [frame.to_local(w["lat"], w["lon"]) for w in waypoints]
    if len(xy) == 1:
        return math.hypot(*xy[0])
    return min(_segment_distance((0.0, 0.0), xy[i], xy[i + 1]) for i in range(len(xy) - 1))


def attach_scan(
    waypoints: list[dict[str, Any]],
    lat: float,
    lon: float,
    scan: dict[str, Any],
    name: str = "",
    snap_m: float = SNAP_M,
) -> None:
    """Give the scan to the waypoint at (lat, lon), or insert a scanning waypoint there.

    ``waypoints`` are plain dicts with ``lat`` and ``lon`` (the shape the model validates);
    the list is changed in place.
    """
    for wp in waypoints:
        if wp.get("scan") is None and distance_m(wp["lat"], wp["lon"], lat, lon) <= snap_m:
            wp["scan"] = scan
            if name and not wp.get("name"):
                wp["name"] = name
            return
    new: dict[str, Any] = {"lat": lat, "lon": lon, "scan": scan}
    if name:
        new["name"] = name
    if len(waypoints) < 2:
        waypoints.append(new)
        return
    # An equirectangular view is plenty to pick the nearest leg at mission scale.
    k = math.cos(math.radians(lat))
    p = (lon * k, lat)
    best_leg, best_d = 0, math.inf
    for i in range(len(waypoints) - 1):
        a = (waypoints[i]["lon"] * k, waypoints[i]["lat"])
        b = (waypoints[i + 1]["lon"] * k, waypoints[i + 1]["lat"])
        d = _segment_distance(p, a, b)
        if d < best_d:
            best_leg, best_d = i, d
    waypoints.insert(best_leg + 1, new)


def _metres(d: float) -> str:
    return f"{d / 1000:.1f} km" if d >= 1000 else f"{d:.1f} m"


def place_point(
    route: dict[str, Any],
    point: dict[str, Any],
    *,
    marked: Literal["scan", "poi"] | None,
    where: str,
    pois: list[dict[str, Any]],
    notes: list[Change],
    report: bool = True,
) -> None:
    """Attach a point to ``route`` as a scan stop, or keep it as a point of interest.

    ``point`` holds ``lat``, ``lon`` and optionally ``name``, ``scan`` (dict), ``id`` and
    ``properties``. ``marked``: what the file says the point is (``scan``: always a stop,
    ``poi``: never), None to decide by distance. ``report`` False keeps our own files' scans
    and points of interest out of the import report.
    """
    lat, lon = float(point["lat"]), float(point["lon"])
    name = str(point.get("name") or "")
    scan = point.get("scan")
    route_label = f"route {route.get('id', '')!r}"
    gap = distance_to_route_m(route["waypoints"], lat, lon)
    if marked == "scan" or (marked is None and gap <= ATTACH_M):
        attach_scan(route["waypoints"], lat, lon, dict(scan or {}), name)
        if report:
            why = "marked as a scan" if marked == "scan" else f"within {ATTACH_M:.0f} m of it"
            notes.append(
                interpreted(where, f"scan stop on {route_label}, {_metres(gap)} away ({why})")
            )
        return
    poi: dict[str, Any] = {"id": str(point.get("id") or f"poi-{len(pois)}"), "lat": lat, "lon": lon}
    if name:
        poi["name"] = name
    if scan:
        poi["scan"] = scan
    if point.get("properties"):
        poi["properties"] = point["properties"]
    pois.append(poi)
    if marked == "poi" and not report:
        return
    notes.append(
        interpreted(
            where,
            f"kept as a point of interest, not a stop: {_metres(gap)} from {route_label} "
            f"(a stop must be marked as a scan or lie within {ATTACH_M:.0f} m)",
        )
    )
