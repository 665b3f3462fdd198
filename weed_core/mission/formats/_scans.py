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

import numpy as np

from weed_core.mission.formats._common import Change, interpreted

_M_PER_DEG_LAT = 110_574.0  # [m] a degree of latitude (WGS84, mid-latitudes)
_M_PER_DEG_LON = 111_320.0  # [m] a degree of longitude on the equator
SNAP_M = 1.0  # [m] a scan this close to a waypoint belongs to it
ATTACH_M = 10.0  # [m] an unmarked point this close to a route's path becomes a scan stop


def attach_scan(
    waypoints: list[dict[str, Any]], lat: float, lon: float, scan: dict[str, Any], name: str = ""
) -> None:
    """Give the scan to the waypoint at (lat, lon), or insert a scanning waypoint there.

    For a file that says the point is a scan (the version-0 draft's ``scan_points``);
    ``waypoints`` are plain dicts with ``lat`` and ``lon``, changed in place.
    """
    if not waypoints:
        # A route without waypoints is refused by validation, which names the field; a scan has
        # nowhere to go before that.
        return
    placer = PointPlacer({"waypoints": waypoints}, [], [])
    point = {"lat": lat, "lon": lon, "scan": scan, "name": name}
    placer.add(point, marked="scan", where="", report=False)
    placer.finish()


def _metres(d: float) -> str:
    return f"{d / 1000:.1f} km" if d >= 1000 else f"{d:.1f} m"


class PointPlacer:
    """Place a file's points on one route: scan stops or points of interest, in one pass.

    Every point is judged against the route as the file gave it (points placed earlier do not
    move the goalposts), and the new stops are inserted at the end in order along each leg,
    so placing thousands of points along a long track stays fast.
    """

    def __init__(
        self, route: dict[str, Any], pois: list[dict[str, Any]], notes: list[Change]
    ) -> None:
        self.route, self.pois, self.notes = route, pois, notes
        wps = route["waypoints"]
        self.lats = np.fromiter((w["lat"] for w in wps), dtype=np.float64, count=len(wps))
        self.lons = np.fromiter((w["lon"] for w in wps), dtype=np.float64, count=len(wps))
        self.taken = np.fromiter((w.get("scan") is not None for w in wps), bool, len(wps))
        self.inserts: list[tuple[int, float, int, dict[str, Any]]] = []
        self.label = f"route {route.get('id', '')!r}"

    def _measure(self, lat: float, lon: float) -> tuple[float, int, float, Any]:
        """Return (distance to the path, nearest leg, position along it, vertex distances)."""
        dlon = (self.lons - lon + 180.0) % 360.0 - 180.0
        x = dlon * (_M_PER_DEG_LON * math.cos(math.radians(lat)))
        y = (self.lats - lat) * _M_PER_DEG_LAT
        vertex = np.hypot(x, y)
        if len(x) == 0:  # a route without waypoints (validation refuses it later)
            return math.inf, 0, 0.0, vertex
        if len(x) == 1:
            return float(vertex[0]), 0, 1.0, vertex
        ax, ay, dx, dy = x[:-1], y[:-1], np.diff(x), np.diff(y)
        length2 = dx * dx + dy * dy
        with np.errstate(invalid="ignore", divide="ignore"):
            t = np.clip(np.where(length2 > 0, -(ax * dx + ay * dy) / length2, 0.0), 0.0, 1.0)
        d = np.hypot(ax + t * dx, ay + t * dy)
        leg = int(np.argmin(d))
        return float(d[leg]), leg, float(t[leg]), vertex

    def add(
        self,
        point: dict[str, Any],
        *,
        marked: Literal["scan", "poi"] | None,
        where: str,
        report: bool = True,
    ) -> None:
        """Judge one point: a scan stop on the route, or a point of interest.

        ``point`` holds ``lat``, ``lon`` and optionally ``name``, ``scan`` (dict), ``id`` and
        ``properties``. ``marked``: what the file says the point is (``scan``: always a stop,
        ``poi``: never), None to decide by distance. ``report`` False keeps our own files'
        scans and points of interest out of the import report.
        """
        lat, lon = float(point["lat"]), float(point["lon"])
        name = str(point.get("name") or "")
        scan = point.get("scan")
        gap, leg, t, vertex = self._measure(lat, lon)
        if len(vertex) == 0:
            marked = "poi"  # no waypoint to stop at: keep the point, the route is refused anyway
        if marked == "scan" or (marked is None and gap <= ATTACH_M):
            self._stop(lat, lon, dict(scan or {}), name, leg, t, vertex)
            if report:
                why = "marked as a scan" if marked == "scan" else f"within {ATTACH_M:.0f} m of it"
                text = f"scan stop on {self.label}, {_metres(gap)} away ({why})"
                self.notes.append(interpreted(where, text))
            return
        poi: dict[str, Any] = {"id": str(point.get("id") or f"poi-{len(self.pois)}")}
        poi.update({"lat": lat, "lon": lon})
        if name:
            poi["name"] = name
        if scan:
            poi["scan"] = scan
        if point.get("properties"):
            poi["properties"] = point["properties"]
        self.pois.append(poi)
        if marked == "poi" and not report:
            return
        self.notes.append(
            interpreted(
                where,
                f"kept as a point of interest, not a stop: {_metres(gap)} from {self.label} "
                f"(a stop must be marked as a scan or lie within {ATTACH_M:.0f} m)",
            )
        )

    def _stop(
        self, lat: float, lon: float, scan: dict[str, Any], name: str, leg: int, t: float, d: Any
    ) -> None:
        wps = self.route["waypoints"]
        for k in np.flatnonzero(~self.taken & (d <= SNAP_M)):
            wp = wps[int(k)]
            self.taken[k] = True
            if wp.get("scan") is not None:
                continue  # given a scan since (by our own file's index)
            wp["scan"] = scan  # on a waypoint: that waypoint scans
            if name and not wp.get("name"):
                wp["name"] = name
            return
        new: dict[str, Any] = {"lat": lat, "lon": lon, "scan": scan}
        if name:
            new["name"] = name
        self.inserts.append((leg, t, len(self.inserts), new))

    def finish(self) -> None:
        """Insert the new stops into their legs, in order along each leg."""
        if not self.inserts:
            return
        by_leg: dict[int, list[dict[str, Any]]] = {}
        for leg, _, _, wp in sorted(self.inserts, key=lambda item: item[:3]):
            by_leg.setdefault(leg, []).append(wp)
        out: list[dict[str, Any]] = []
        for k, wp in enumerate(self.route["waypoints"]):
            out.append(wp)
            out.extend(by_leg.get(k, ()))
        self.route["waypoints"][:] = out
        self.inserts = []
