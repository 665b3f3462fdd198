"""GeoJSON (RFC 7946, lon/lat order) with the roles of DESIGN, lossless for our model.

Features by ``properties.role``: ``route`` (LineString; ``name``, ``priority`` 0 = primary,
``id``, ``speed``, ``heading`` and per-waypoint attributes in ``waypoints``), ``scan`` (Point;
``route`` and ``waypoint`` index say whose scan it is), ``obstacle`` (Polygon, or LineString for
a line obstacle) and ``nogo`` (Polygon), ``geofence`` (Polygon), ``target`` (Point), ``hazard``
(Polygon) and ``rally`` (Point). Items the planner must not see carry ``world: true``. Mission
name, description, origin and settings travel in the top-level foreign member ``weed``.

Rings are written closed and counter-clockwise (the right-hand rule); when that reverses the
model's order the feature says ``ring_reversed: true`` so reading restores it exactly.
Foreign GeoJSON without roles also loads: LineStrings become routes, Polygons obstacles.
"""

from __future__ import annotations

from typing import Any

from weed_core.mission.errors import MissionError
from weed_core.mission.formats._common import (
    ExportResult,
    check_latlon,
    dump_json,
    parse_json,
    validate_mission,
)
from weed_core.mission.formats._scans import attach_scan
from weed_core.mission.model import FORMAT_NAME, FORMAT_VERSION, LatLon, Mission, Waypoint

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


def _area_feature(role: str, item: Any, world: bool, extra: dict[str, Any]) -> dict[str, Any]:
    props: dict[str, Any] = {"role": role, **extra}
    if world:
        props["world"] = True
    if getattr(item, "shape", "polygon") == "line":
        return _feature(_line([(p.lat, p.lon) for p in item.points]), props)
    geometry, reversed_ = _polygon(item.points)
    if reversed_:
        props["ring_reversed"] = True
    return _feature(geometry, props)


def _attrs(item: Any, exclude: set[str]) -> dict[str, Any]:
    return dict(item.model_dump(mode="json", exclude=exclude))


def _waypoint_attrs(wp: Waypoint) -> dict[str, Any]:
    """Return a waypoint's attributes besides position and scan, leaving out top-level defaults."""
    attrs = wp.model_dump(mode="json", exclude={"lat", "lon", "scan"})
    defaults = _DEFAULT_WAYPOINT
    return {k: v for k, v in attrs.items() if v != defaults.get(k)}


def to_feature_collection(mission: Mission) -> dict[str, Any]:
    """Build the GeoJSON FeatureCollection of a mission."""
    features: list[dict[str, Any]] = []
    for priority, route in enumerate(mission.routes):
        props = {"role": "route", "priority": priority, **_attrs(route, {"waypoints"})}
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
        props = {"role": "target", "world": True, **_attrs(target, {"lat", "lon"})}
        features.append(_feature({"type": "Point", "coordinates": [target.lon, target.lat]}, props))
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
    return {"type": "FeatureCollection", "weed": weed, "features": features}


def write(mission: Mission) -> ExportResult:
    """Write GeoJSON; the round trip through :func:`read` is lossless."""
    return ExportResult(dump_json(to_feature_collection(mission)), MEDIA_TYPE, ".geojson", [])


# --- reading ------------------------------------------------------------------------------


def _position(value: Any, file: str, item: str) -> tuple[float, float]:
    if (
        not isinstance(value, list)
        or len(value) < 2
        or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in value[:2])
    ):
        raise MissionError.single(file, item, "geometry.coordinates", "expected [lon, lat]")
    check_latlon(float(value[1]), float(value[0]), file, item, "geometry.coordinates")
    return float(value[1]), float(value[0])


def _positions(value: Any, file: str, item: str) -> list[tuple[float, float]]:
    if not isinstance(value, list):
        raise MissionError.single(file, item, "geometry.coordinates", "expected a list")
    return [_position(v, file, item) for v in value]


def _ring(
    geometry: dict[str, Any], file: str, item: str, reversed_: bool
) -> list[dict[str, float]]:
    rings = geometry.get("coordinates")
    if not isinstance(rings, list) or not rings:
        raise MissionError.single(file, item, "geometry.coordinates", "a Polygon needs a ring")
    ring = _positions(rings[0], file, item)
    if len(ring) > 1 and ring[0] == ring[-1]:
        ring = ring[:-1]
    if reversed_ and ring:
        ring = [ring[0], *reversed(ring[1:])]
    return [{"lat": lat, "lon": lon} for lat, lon in ring]


_SINGLE = {"MultiPoint": "Point", "MultiLineString": "LineString", "MultiPolygon": "Polygon"}


def _split_multi(features: list[Any]) -> list[tuple[str, Any]]:
    """Split Multi* geometries into one feature per part (ids get a -1, -2, ... suffix)."""
    out: list[tuple[str, Any]] = []
    for i, feature in enumerate(features):
        geometry = feature.get("geometry") if isinstance(feature, dict) else None
        gtype = geometry.get("type") if isinstance(geometry, dict) else None
        gtype = gtype if isinstance(gtype, str) else None
        parts = geometry.get("coordinates") if isinstance(geometry, dict) else None
        if gtype not in _SINGLE or not isinstance(parts, list):
            out.append((str(i), feature))
            continue
        props = feature.get("properties") if isinstance(feature.get("properties"), dict) else {}
        for k, part in enumerate(parts):
            single = dict(props)
            if "id" in single:
                single["id"] = f"{single['id']}-{k + 1}"
            geometry = {"type": _SINGLE[gtype], "coordinates": part}
            out.append(
                (f"{i}].parts[{k}", {"type": "Feature", "geometry": geometry, "properties": single})
            )
    return out


_KNOWN_ROLES = {"route", "scan", "obstacle", "nogo", "geofence", "target", "hazard", "rally"}
_AREA_TYPES = ("Polygon", "LineString")


def read_feature_collection(doc: Any, file: str, notes: list[str]) -> dict[str, Any]:
    """Build the plain-data mission of a FeatureCollection (validated by the caller)."""
    if not isinstance(doc, dict) or doc.get("type") != "FeatureCollection":
        raise MissionError.single(file, "document", "type", "expected a GeoJSON FeatureCollection")
    features = doc.get("features")
    if not isinstance(features, list):
        raise MissionError.single(file, "document", "features", "expected a list of features")
    weed: dict[str, Any] = doc["weed"] if isinstance(doc.get("weed"), dict) else {}
    routes: list[tuple[float, dict[str, Any]]] = []
    scans: list[tuple[str, dict[str, Any], dict[str, Any]]] = []
    out: dict[str, Any] = {"obstacles": [], "nogo": [], "rally_points": []}
    world: dict[str, list[Any]] = {"obstacles": [], "hazards": [], "targets": []}
    for i, feature in _split_multi(features):
        item = f"features[{i}]"
        if not isinstance(feature, dict) or not isinstance(feature.get("geometry"), dict):
            notes.append(f"{item}: ignored (not a feature with a geometry)")
            continue
        geometry = feature["geometry"]
        gtype = geometry.get("type")
        props: dict[str, Any] = (
            feature["properties"] if isinstance(feature.get("properties"), dict) else {}
        )
        role = props.get("role")
        if not isinstance(role, str | None):
            notes.append(f"{item}: ignored (role is not a string)")
            continue
        if role is None:
            role = {"LineString": "route", "Polygon": "obstacle", "Point": "scan"}.get(str(gtype))
        if role not in _KNOWN_ROLES:
            notes.append(f"{item}: ignored ({gtype} with role {role!r})")
            continue
        item = f"{item} role {role!r}"
        attrs = {k: v for k, v in props.items() if k not in ("role", "world", "ring_reversed")}
        if "id" not in attrs and isinstance(feature.get("id"), str | int):
            attrs["id"] = str(feature["id"])
        if role == "route":
            if gtype != "LineString":
                raise MissionError.single(file, item, "geometry.type", "a route is a LineString")
            points = _positions(geometry.get("coordinates"), file, item)
            extra = attrs.pop("waypoints", None)
            if isinstance(extra, list) and len(extra) < len(points):
                points = points[: len(extra)]  # a one-waypoint route was written twice
            waypoints = []
            for j, (lat, lon) in enumerate(points):
                wp = {"lat": lat, "lon": lon}
                if isinstance(extra, list) and j < len(extra) and isinstance(extra[j], dict):
                    wp = {**extra[j], **wp}
                waypoints.append(wp)
            priority = attrs.pop("priority", len(routes))
            attrs.setdefault("id", f"route-{len(routes)}")
            key = priority if isinstance(priority, int | float) else len(routes)
            routes.append((float(key), {**attrs, "waypoints": waypoints}))
        elif role in ("scan", "target", "rally"):
            if gtype != "Point":
                raise MissionError.single(file, item, "geometry.type", f"a {role} is a Point")
            lat, lon = _position(geometry.get("coordinates"), file, item)
            if role == "scan":
                scans.append((str(attrs.pop("route", "")), attrs, {"lat": lat, "lon": lon}))
            elif role == "target":
                attrs.setdefault("id", f"target-{len(world['targets'])}")
                world["targets"].append({**attrs, "lat": lat, "lon": lon})
            else:
                out["rally_points"].append({"lat": lat, "lon": lon})
        else:
            if gtype not in _AREA_TYPES or (gtype == "LineString" and role != "obstacle"):
                raise MissionError.single(file, item, "geometry.type", f"a {role} is a Polygon")
            if gtype == "LineString":
                pts = _positions(geometry.get("coordinates"), file, item)
                points_ = [{"lat": a, "lon": b} for a, b in pts]
                attrs["shape"] = "line"
            else:
                points_ = _ring(geometry, file, item, bool(props.get("ring_reversed")))
                if len(geometry.get("coordinates", [])) > 1:
                    notes.append(f"{item}: holes dropped (only the outer ring is kept)")
            is_world = bool(props.get("world"))
            if role == "geofence":
                out["geofence"] = {"points": points_}
                continue
            group = {
                "obstacle": world["obstacles"] if is_world else out["obstacles"],
                "nogo": out["nogo"],
                "hazard": world["hazards"],
            }[role]
            attrs.setdefault("id", f"{role}-{len(group)}")
            group.append({**attrs, "points": points_})
    if not routes:
        raise MissionError.single(file, "document", "features", "no route (a LineString) found")
    routes.sort(key=lambda pair: pair[0])
    route_list = [route for _, route in routes]
    by_id = {str(route.get("id")): route for route in route_list}
    for route_id, attrs, pos in scans:
        index: Any = attrs.pop("waypoint", None)
        name = str(attrs.pop("name", ""))
        route = by_id.get(route_id, route_list[0])
        wps = route["waypoints"]
        if isinstance(index, int) and 0 <= index < len(wps):
            wps[index]["scan"] = attrs
            if name:
                wps[index]["name"] = name
        else:
            attach_scan(wps, pos["lat"], pos["lon"], attrs, name)
    first = route_list[0]["waypoints"][0] if route_list[0]["waypoints"] else {"lat": 0, "lon": 0}
    mission: dict[str, Any] = {
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION,
        "origin": weed.get("origin") or {"lat": first["lat"], "lon": first["lon"]},
        "routes": route_list,
        **out,
        "world": world,
    }
    for member in ("name", "description", "settings"):
        if member in weed:
            mission[member] = weed[member]
    return mission


def read(data: bytes, file: str, notes: list[str] | None = None) -> Mission:
    """Read GeoJSON (ours or foreign); ``notes`` collects what was ignored."""
    doc = parse_json(data, file)
    return validate_mission(
        read_feature_collection(doc, file, notes if notes is not None else []), file
    )
