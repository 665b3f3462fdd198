"""Place scan points from formats that keep them apart from the route (GPX, KML, GeoJSON, v0).

A scan point becomes the scan of a waypoint it sits on (within a snap distance); otherwise it
becomes a new waypoint inserted into the route's nearest leg, so the robot drives to where the
planner put the scan instead of scanning somewhere on the way.
"""

from __future__ import annotations

import math
from typing import Any

from weed_core.geo import distance_m

SNAP_M = 1.0  # a scan this close to a waypoint belongs to it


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
