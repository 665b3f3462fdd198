"""GPX 1.1 via gpxpy: routes and tracks become routes, waypoints scan stops or points of interest.

Reading: each ``<rte>`` and then each ``<trk>`` segment becomes a route, in file order (the
first is primary). Tracks are recorded paths with a point every metre or so, far too dense to
drive as waypoints (zig-zag), so they are simplified to within 0.5 m, keeping original points.
A ``<wpt type="scan">``, or any ``<wpt>`` within 10 m of the primary route, becomes a scan stop
on it (see :mod:`._scans`); any other ``<wpt>`` is kept as a point of interest, so a far-away
waypoint never rewrites the route. A file of waypoints only becomes one route through them, or
points of interest (the user's choice, :mod:`._partial`).

Writing: every route as an ``<rte>`` (``name`` = id, ``desc`` = name, ``number`` = priority),
the primary route's scans as ``<wpt type="scan">`` with the scan in ``desc`` as ``key=value``,
points of interest as ``<wpt type="poi">``.
"""

from __future__ import annotations

import re
from typing import Any, Literal

import gpxpy
import gpxpy.gpx
from shapely.geometry import LineString

from weed_core.geo import LocalFrame
from weed_core.mission.errors import MissionError
from weed_core.mission.formats._common import (
    Change,
    ExportResult,
    ImportOptions,
    decode_text,
    dropped,
    slug_id,
    validate_mission,
)
from weed_core.mission.formats._partial import placeholder_route, take_points
from weed_core.mission.formats._scans import PointPlacer
from weed_core.mission.formats._xml import parse_xml, xml_safe
from weed_core.mission.model import FORMAT_NAME, FORMAT_VERSION, Mission, Scan

MEDIA_TYPE = "application/gpx+xml"
TRACK_TOLERANCE_M = 0.5
_SCAN_FIELDS = ("sweep_deg", "center_deg", "rate_deg_s", "frame_step_deg")


def _scan_text(scan: Scan) -> str:
    return " ".join(
        f"{k}={getattr(scan, k)!r}" for k in _SCAN_FIELDS if getattr(scan, k) is not None
    )


def _parse_scan(text: str | None) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in re.findall(r"(\w+)=([-+0-9.eE]+)", text or ""):
        if key in _SCAN_FIELDS:
            try:
                out[key] = float(value)
            except ValueError:
                continue
    return out


def simplify_track(points: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """Drop track points within the tolerance of the line through their neighbours."""
    if len(points) < 3:
        return points
    frame = LocalFrame(points[0][0], points[0][1])
    local = [frame.to_local(lat, lon) for lat, lon in points]
    kept = LineString(local).simplify(TRACK_TOLERANCE_M, preserve_topology=False)
    index = {xy: i for i, xy in reversed(list(enumerate(local)))}
    return [points[index[(x, y)]] for x, y in kept.coords]


def _unique_id(wanted: str | None, fallback: str, used: set[str]) -> str:
    base = slug_id(wanted, fallback)
    candidate, n = base, 1
    while candidate in used:
        n += 1
        candidate = f"{base}-{n}"
    used.add(candidate)
    return candidate


def read(
    data: bytes,
    file: str,
    notes: list[Change] | None = None,
    options: ImportOptions | None = None,
) -> Mission:
    """Read a GPX file."""
    notes = notes if notes is not None else []
    parse_xml(data, file)  # refuses DTDs and entities before gpxpy sees the text
    text = decode_text(data, file)
    try:
        doc = gpxpy.parse(text)
    except Exception as exc:  # gpxpy's own failures on bad input are not all GPXException
        raise MissionError.single(file, "document", "", f"not a valid GPX file: {exc}") from exc
    used: set[str] = set()
    routes: list[dict[str, Any]] = []
    for r, rte in enumerate(doc.routes):
        waypoints = [
            {"lat": p.latitude, "lon": p.longitude, "name": p.name or ""} for p in rte.points
        ]
        if not waypoints:
            notes.append(dropped("empty route ignored", f"rte[{r}]"))
            continue
        route = {"id": _unique_id(rte.name, f"route-{len(routes)}", used), "waypoints": waypoints}
        if rte.description:
            route["name"] = rte.description[:200]
        routes.append(route)
    for t, trk in enumerate(doc.tracks):
        for s, seg in enumerate(trk.segments):
            raw = [(p.latitude, p.longitude) for p in seg.points]
            if not raw:
                continue
            points = simplify_track(raw)
            if len(points) < len(raw):
                notes.append(
                    Change(
                        "changed",
                        f"trk[{t}] trkseg[{s}]",
                        f"track simplified from {len(raw)} to {len(points)} points "
                        f"(within {TRACK_TOLERANCE_M} m)",
                    )
                )
            wanted = trk.name if len(trk.segments) == 1 else f"{trk.name}-{s}" if trk.name else None
            routes.append(
                {
                    "id": _unique_id(wanted, f"track-{t}-{s}", used),
                    "name": (trk.name or "")[:200],
                    "waypoints": [{"lat": a, "lon": b} for a, b in points],
                }
            )
    pois: list[dict[str, Any]] = []
    if not routes:
        if not doc.waypoints:
            raise MissionError.single(file, "document", "", "no route, track or waypoint found")
        found: list[dict[str, Any]] = []
        for n, w in enumerate(doc.waypoints):
            point: dict[str, Any] = {"lat": w.latitude, "lon": w.longitude, "name": w.name or ""}
            if (w.type or "").lower() == "scan":
                point["scan"] = _parse_scan(w.description)
            point["id"] = _unique_id(w.name, f"poi-{n}", used)
            found.append(point)
        routes, pois = take_points(found, options or ImportOptions(), notes, "waypoints")
    else:
        placer = PointPlacer(routes[0], pois, notes)
        for n, w in enumerate(doc.waypoints):
            kind = (w.type or "").lower()
            marked: Literal["scan", "poi"] | None = (
                "scan" if kind == "scan" else "poi" if kind == "poi" else None
            )
            point = {
                "lat": w.latitude,
                "lon": w.longitude,
                "name": w.name or "",
                "scan": _parse_scan(w.description) if marked else None,
                "id": _unique_id(w.name, f"poi-{n}", used),
            }
            placer.add(point, marked=marked, where=f"wpt[{n}]")
        placer.finish()
    mission: dict[str, Any] = {
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION,
        "name": (doc.name or "untitled")[:200],
        "description": (doc.description or "")[:20_000],
        "routes": routes,
        "points_of_interest": pois,
    }
    placeholder_route(mission, notes)
    first = mission["routes"][0]["waypoints"][0]
    mission["origin"] = {"lat": first["lat"], "lon": first["lon"]}
    return validate_mission(mission, file)


def write(mission: Mission) -> ExportResult:
    """Write routes and the primary route's scans as GPX 1.1."""
    doc = gpxpy.gpx.GPX()
    doc.name = xml_safe(mission.name)
    doc.description = xml_safe(mission.description) or None
    doc.creator = "weed"
    lost: list[str] = []
    for priority, route in enumerate(mission.routes):
        name = xml_safe(route.name) or None
        rte = gpxpy.gpx.GPXRoute(name=route.id, description=name, number=priority)
        for wp in route.waypoints:
            point = gpxpy.gpx.GPXRoutePoint(wp.lat, wp.lon, name=xml_safe(wp.name) or None)
            rte.points.append(point)
        doc.routes.append(rte)
    for wp in mission.primary.waypoints:
        if wp.scan is not None:
            doc.waypoints.append(
                gpxpy.gpx.GPXWaypoint(
                    wp.lat,
                    wp.lon,
                    name=xml_safe(wp.name) or None,
                    description=_scan_text(wp.scan),
                    type="scan",
                )
            )
    if any(w.scan for r in mission.backups for w in r.waypoints):
        lost.append("scans on backup routes (GPX waypoints attach to the primary route)")
    if any(w.pause_s or w.heading or w.speed_mps for r in mission.routes for w in r.waypoints):
        lost.append("waypoint pauses, heading modes and speeds")
    if any(r.speed != "conservative" or r.heading.mode != "along_track" for r in mission.routes):
        lost.append("route speed profiles and heading modes")
    if mission.obstacles or mission.nogo or mission.geofence or mission.rally_points:
        lost.append("obstacles, no-go areas, geofence and rally points")
    w = mission.world
    if w.obstacles or w.hazards or w.targets:
        lost.append("the simulator's world (unknown obstacles, hazards, targets)")
    for poi in mission.points_of_interest:
        doc.waypoints.append(
            gpxpy.gpx.GPXWaypoint(
                poi.lat,
                poi.lon,
                name=xml_safe(poi.name or poi.id),
                description=_scan_text(poi.scan) if poi.scan else None,
                type="poi",
            )
        )
    lost.append("mission origin (the first waypoint becomes it) and settings")
    body = doc.to_xml(version="1.1").encode()
    return ExportResult(body, MEDIA_TYPE, ".gpx", [dropped(what) for what in lost])
