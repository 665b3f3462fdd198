"""GeoJSON (RFC 7946, lon/lat order) with the roles of DESIGN, lossless for our model.

Features by ``properties.role``: ``route`` (LineString; ``name``, ``priority`` 0 = primary,
``id``, ``speed``, ``heading`` and per-waypoint attributes in ``waypoints``), ``scan`` (Point;
``route`` and ``waypoint`` index say whose scan it is), ``obstacle`` (Polygon, or LineString for
a line obstacle) and ``nogo`` (Polygon), ``geofence`` (Polygon), ``target`` (Point), ``hazard``
(Polygon), ``rally`` (Point), ``interest`` (Polygon; ``id``, ``name``, ``value``) and ``survey``
(Polygon: the survey area, with ``target_class``, ``reserve_fraction`` and ``end``; a survey
without an area, which means the geofence, travels in the ``weed`` member instead). Items the
planner must not see carry ``world: true``. Mission name, description, origin and settings
travel in the top-level foreign member ``weed``.

Rings are written closed and counter-clockwise (the right-hand rule); when that reverses the
model's order the feature says ``ring_reversed: true`` so reading restores it exactly. Points
of interest are Point features with ``role`` ``poi``. An item's foreign ``properties`` (kept
from another tool's file) are written back beside ours. Reading any tool's GeoJSON is in
:mod:`._geojson_read`.
"""

from __future__ import annotations

from typing import Any

from weed_core.mission.errors import MissionError
from weed_core.mission.formats._common import (
    Change,
    ExportResult,
    ImportOptions,
    dump_json,
    parse_json,
    validate_mission,
)
from weed_core.mission.formats._geojson_read import read_geojson
from weed_core.mission.model import FORMAT_VERSION, LatLon, Mission, Waypoint

MEDIA_TYPE = "application/geo+json"
GEOJSON_FORMAT = "weed-mission-geojson"
_DEFAULT_WAYPOINT = Waypoint(lat=0, lon=0).model_dump(mode="json")


# --- writing ------------------------------------------------------------------------------


def _ring_area2(points: list[tuple[float, float]]) -> float:
    return sum(
        points[i][0] * points[(i + 1) % len(points)][1]
        - points[(i + 1) % len(points)][0] * points[i][1]
        for i in range(len(points))
    )


def _polygon(points: tuple[LatLon, ...]) -> tuple[dict[str, Any], bool]:
    ring = [(p.lon, p.lat) for p in points]
    reversed_ = _ring_area2(ring) < 0
    if reversed_:
        ring = [ring[0], *reversed(ring[1:])]
    coords = [[x, y] for x, y in ring] + [[ring[0][0], ring[0][1]]]
    return {"type": "Polygon", "coordinates": [coords]}, reversed_


def _line(points: list[tuple[float, float]]) -> dict[str, Any]:
    coords = [[lon, lat] for lat, lon in points]
    if len(coords) == 1:  # RFC 7946 wants two positions; repeat the only one
        coords.append(list(coords[0]))
    return {"type": "LineString", "coordinates": coords}


def _feature(geometry: dict[str, Any], properties: dict[str, Any]) -> dict[str, Any]:
    return {"type": "Feature", "geometry": geometry, "properties": properties}


def _foreign(item: Any) -> dict[str, Any]:
    """Return the item's kept foreign properties (ours are written after them and win)."""
    return dict(getattr(item, "properties", {}) or {})


def _area_feature(role: str, item: Any, world: bool, extra: dict[str, Any]) -> dict[str, Any]:
    props: dict[str, Any] = {**_foreign(item), "role": role, **extra}
    if world:
        props["world"] = True
    if getattr(item, "shape", "polygon") == "line":
        return _feature(_line([(p.lat, p.lon) for p in item.points]), props)
    geometry, reversed_ = _polygon(item.points)
    if reversed_:
        props["ring_reversed"] = True
    return _feature(geometry, props)


def _attrs(item: Any, exclude: set[str]) -> dict[str, Any]:
    return dict(item.model_dump(mode="json", exclude=exclude | {"properties"}))


def _waypoint_attrs(wp: Waypoint) -> dict[str, Any]:
    """Return a waypoint's attributes besides position and scan, leaving out top-level defaults."""
    attrs = wp.model_dump(mode="json", exclude={"lat", "lon", "scan"})
    defaults = _DEFAULT_WAYPOINT
    return {k: v for k, v in attrs.items() if v != defaults.get(k)}


def to_feature_collection(mission: Mission) -> dict[str, Any]:
    """Build the GeoJSON FeatureCollection of a mission."""
    features: list[dict[str, Any]] = []
    for priority, route in enumerate(mission.routes):
        props = {
            **_foreign(route),
            "role": "route",
            "priority": priority,
            **_attrs(route, {"waypoints"}),
        }
        props["waypoints"] = [_waypoint_attrs(wp) for wp in route.waypoints]
        features.append(_feature(_line([(w.lat, w.lon) for w in route.waypoints]), props))
        for index, wp in enumerate(route.waypoints):
            if wp.scan is not None:
                scan_props = {"role": "scan", "route": route.id, "waypoint": index}
                scan_props.update(wp.scan.model_dump(mode="json"))
                if wp.name:
                    scan_props["name"] = wp.name
                geometry = {"type": "Point", "coordinates": [wp.lon, wp.lat]}
                features.append(_feature(geometry, scan_props))
    for world, obstacles in ((False, mission.obstacles), (True, mission.world.obstacles)):
        for ob in obstacles:
            features.append(_area_feature("obstacle", ob, world, _attrs(ob, {"points"})))
    for area in mission.nogo:
        features.append(_area_feature("nogo", area, False, _attrs(area, {"points"})))
    if mission.geofence is not None:
        features.append(_area_feature("geofence", mission.geofence, False, {}))
    for hazard in mission.world.hazards:
        features.append(_area_feature("hazard", hazard, True, _attrs(hazard, {"points"})))
    for target in mission.world.targets:
        props = {**_foreign(target), "role": "target", "world": True}
        props.update(_attrs(target, {"lat", "lon"}))
        features.append(_feature({"type": "Point", "coordinates": [target.lon, target.lat]}, props))
    for poi in mission.points_of_interest:
        props = {**_foreign(poi), "role": "poi", **_attrs(poi, {"lat", "lon"})}
        if props.get("scan") is None:
            props.pop("scan", None)
        features.append(_feature({"type": "Point", "coordinates": [poi.lon, poi.lat]}, props))
    for interest in mission.interest_areas:
        extra = _attrs(interest, {"points"})
        features.append(_area_feature("interest", interest, False, extra))
    survey = mission.survey
    if survey is not None and survey.area is not None:
        geometry, reversed_ = _polygon(survey.area)
        props = {"role": "survey", **_attrs(survey, {"area"})}
        if reversed_:
            props["ring_reversed"] = True
        features.append(_feature(geometry, props))
    for point in mission.rally_points:
        geometry = {"type": "Point", "coordinates": [point.lon, point.lat]}
        features.append(_feature(geometry, {"role": "rally"}))
    weed = {
        "format": GEOJSON_FORMAT,
        "version": FORMAT_VERSION,
        "name": mission.name,
        "description": mission.description,
        "origin": mission.origin.model_dump(mode="json"),
        "settings": mission.settings.model_dump(mode="json"),
    }
    if survey is not None and survey.area is None:
        weed["survey"] = survey.model_dump(mode="json")
    return {"type": "FeatureCollection", "weed": weed, "features": features}


def write(mission: Mission) -> ExportResult:
    """Write GeoJSON; the round trip through :func:`read` is lossless."""
    return ExportResult(dump_json(to_feature_collection(mission)), MEDIA_TYPE, ".geojson", [])


# --- reading ------------------------------------------------------------------------------


def read(
    data: bytes,
    file: str,
    notes: list[Change] | None = None,
    options: ImportOptions | None = None,
) -> Mission:
    """Read GeoJSON (ours or any tool's); ``notes`` collects how each feature was taken."""
    doc = parse_json(data, file)
    if not isinstance(doc, dict):
        raise MissionError.single(file, "document", "", "GeoJSON is a JSON object")
    plain = read_geojson(doc, file, notes if notes is not None else [], options)
    return validate_mission(plain, file)
