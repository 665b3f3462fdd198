"""Read GeoJSON (RFC 7946) from any tool into the plain-data mission.

Accepted: a FeatureCollection, a single Feature, a bare geometry, a GeometryCollection, and
Multi* geometries (each part becomes its own item, ids suffixed ``-1``, ``-2``, ...); positions
may carry an altitude, which is dropped. Feature ids may be strings or numbers.

A feature with our ``properties.role`` is read as that item; properties the item does not
have are kept in its ``properties`` (written back on GeoJSON export). A feature without a role
is taken by its geometry: LineString a route, Polygon a known obstacle or a no-go area (the
user's choice, :class:`ImportOptions`), Point a scan stop when within 10 m of the primary route
else a point of interest (:mod:`._scans`). Only its ``name`` is read; every other property is
kept as is. Each such choice goes into the import report.
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel

from weed_core.mission.errors import MissionError
from weed_core.mission.formats._common import (
    Change,
    ImportOptions,
    check_latlon,
    dropped,
    interpreted,
    slug_id,
)
from weed_core.mission.formats._partial import placeholder_route, take_points
from weed_core.mission.formats._scans import PointPlacer
from weed_core.mission.model import (
    FORMAT_NAME,
    FORMAT_VERSION,
    MAX_ROUTES,
    InterestArea,
    NoGoArea,
    Obstacle,
    PointOfInterest,
    Route,
    Scan,
    Survey,
    Target,
)

GEOMETRIES = {
    "Point",
    "MultiPoint",
    "LineString",
    "MultiLineString",
    "Polygon",
    "MultiPolygon",
    "GeometryCollection",
}
_SINGLE = {"MultiPoint": "Point", "MultiLineString": "LineString", "MultiPolygon": "Polygon"}
KNOWN_ROLES = {
    "route",
    "scan",
    "poi",
    "obstacle",
    "nogo",
    "geofence",
    "target",
    "hazard",
    "rally",
    "interest",
    "survey",
}
# Our own property keys that are not model fields; never kept as foreign properties.
_RESERVED = {"role", "world", "ring_reversed", "priority", "route", "waypoint", "waypoints"}


def _fields(model: type[BaseModel]) -> set[str]:
    return set(model.model_fields) - {"points", "lat", "lon", "properties"}


_ROLE_FIELDS: dict[str, set[str]] = {
    "route": _fields(Route),
    "obstacle": _fields(Obstacle),
    "nogo": _fields(NoGoArea),
    "geofence": set(),
    "hazard": {"id", "name", "kind"},
    "target": _fields(Target),
    "scan": _fields(Scan) | {"name"},
    "poi": _fields(PointOfInterest),
    "rally": set(),
    "interest": _fields(InterestArea),
    "survey": set(Survey.model_fields) - {"area"},
}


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
    geometry: dict[str, Any], file: str, item: str, reversed_: bool, notes: list[Change]
) -> list[dict[str, float]]:
    rings = geometry.get("coordinates")
    if not isinstance(rings, list) or not rings:
        raise MissionError.single(file, item, "geometry.coordinates", "a Polygon needs a ring")
    ring = _positions(rings[0], file, item)
    if len(ring) > 1 and ring[0] == ring[-1]:
        ring = ring[:-1]
    if reversed_ and ring:
        ring = [ring[0], *reversed(ring[1:])]
    if len(rings) > 1:
        notes.append(dropped("holes (only the outer ring is kept)", item))
    return [{"lat": lat, "lon": lon} for lat, lon in ring]


def _top_level(doc: Any, file: str) -> list[tuple[str, Any]]:
    """Return the document's features with where each is, whatever the top-level type."""
    kind = doc.get("type") if isinstance(doc, dict) else None
    if kind == "FeatureCollection":
        features = doc.get("features")
        if not isinstance(features, list):
            raise MissionError.single(file, "document", "features", "expected a list of features")
        return [(f"features[{i}]", f) for i, f in enumerate(features)]
    if kind == "Feature":
        return [("feature", doc)]
    if kind in GEOMETRIES:
        return [("geometry", {"type": "Feature", "geometry": doc, "properties": None})]
    shown = repr(kind)[:40] if kind is not None else "no type"
    raise MissionError.single(
        file,
        "document",
        "type",
        f"expected GeoJSON: a FeatureCollection, a Feature or a geometry ({shown} found)",
    )


def _explode(where: str, feature: Any, notes: list[Change]) -> list[tuple[str, dict[str, Any]]]:
    """Split GeometryCollections and Multi* geometries into one single feature per part."""
    if not isinstance(feature, dict) or not isinstance(feature.get("geometry"), dict):
        notes.append(dropped("not a feature with a geometry (null geometry?)", where))
        return []
    geometry = feature["geometry"]
    gtype = geometry.get("type")
    raw_props = feature.get("properties")
    props: dict[str, Any] = raw_props if isinstance(raw_props, dict) else {}
    fid = feature.get("id", props.get("id"))
    # A bare geometry's members are named from the document; a feature's under its geometry.
    prefix = "" if where == "geometry" else f"{where}.geometry."

    def part(k: int, geom: Any, label: str) -> dict[str, Any]:
        single = dict(props)
        if isinstance(fid, str | int) and not isinstance(fid, bool):
            single["id"] = f"{fid}-{k + 1}"
        return {"type": "Feature", "geometry": geom, "properties": single, "_where": label}

    if gtype == "GeometryCollection":
        members = geometry.get("geometries")
        if not isinstance(members, list):
            notes.append(dropped("a GeometryCollection without geometries", where))
            return []
        out = []
        for k, geom in enumerate(members):
            label = f"{prefix}geometries[{k}]"
            out += _explode(label, part(k, geom, label), notes)
        return out
    parts = geometry.get("coordinates")
    if gtype in _SINGLE and isinstance(parts, list):
        labels = [f"{prefix}coordinates[{k}]" for k in range(len(parts))]
        return [
            (labels[k], part(k, {"type": _SINGLE[str(gtype)], "coordinates": c}, labels[k]))
            for k, c in enumerate(parts)
        ]
    return [(feature.get("_where", where), feature)]


def _has_altitude(coordinates: Any) -> bool:
    """Tell whether a geometry's first position carries a third (altitude) value."""
    while isinstance(coordinates, list) and coordinates and isinstance(coordinates[0], list):
        coordinates = coordinates[0]
    return isinstance(coordinates, list) and len(coordinates) > 2


class _Ids:
    """Hand out item ids that are valid and unique across the mission."""

    def __init__(self) -> None:
        self.used: set[str] = set()

    def take(self, wanted: Any, fallback: str) -> str:
        text = str(wanted) if isinstance(wanted, str | int) and not isinstance(wanted, bool) else ""
        base = slug_id(text, fallback)
        candidate, n = base, 1
        while candidate in self.used:
            n += 1
            candidate = f"{base}-{n}"
        self.used.add(candidate)
        return candidate


def read_geojson(
    doc: Any, file: str, notes: list[Change], options: ImportOptions | None = None
) -> dict[str, Any]:
    """Build the plain-data mission of a GeoJSON document (validated by the caller)."""
    options = options or ImportOptions()
    weed: dict[str, Any] = doc["weed"] if isinstance(doc.get("weed"), dict) else {}
    ids = _Ids()
    routes: list[tuple[float, dict[str, Any]]] = []
    points: list[tuple[str, str | None, dict[str, Any], dict[str, Any]]] = []
    out: dict[str, Any] = {"obstacles": [], "nogo": [], "rally_points": [], "interest_areas": []}
    if isinstance(weed.get("survey"), dict):
        out["survey"] = dict(weed["survey"])  # a survey of the geofence has no feature
    world: dict[str, list[Any]] = {"obstacles": [], "hazards": [], "targets": []}
    flat = [pair for where, f in _top_level(doc, file) for pair in _explode(where, f, notes)]
    if any(_has_altitude(f["geometry"].get("coordinates")) for _, f in flat):
        notes.append(dropped("altitudes (third position values): the robot drives on the ground"))
    for item, feature in flat:
        geometry = feature["geometry"]
        gtype = str(geometry.get("type"))
        props: dict[str, Any] = (
            feature["properties"] if isinstance(feature.get("properties"), dict) else {}
        )
        role = props.get("role")
        foreign = role is None
        if foreign:
            role = {"LineString": "route", "Polygon": options.polygons, "Point": None}.get(gtype)
            if gtype not in ("LineString", "Polygon", "Point"):
                notes.append(
                    dropped(f"a {gtype[:30]} geometry is not one this planner reads", item)
                )
                continue
        elif not isinstance(role, str) or role not in KNOWN_ROLES:
            notes.append(dropped(f"role {str(role)[:40]!r} is not one this planner knows", item))
            continue
        known = {"name"} if foreign else _ROLE_FIELDS[role or "poi"]
        attrs = {k: v for k, v in props.items() if k in known}
        if foreign and not isinstance(attrs.get("name", ""), str):
            attrs.pop("name")
        extra = {
            k: v for k, v in props.items() if k not in attrs and k not in _RESERVED and k != "id"
        }
        fid = props.get("id", feature.get("id"))
        if role is None:  # a foreign Point: a scan stop or a point of interest, by distance
            lat, lon = _position(geometry.get("coordinates"), file, item)
            point = {**attrs, "lat": lat, "lon": lon, "properties": extra}
            point["id"] = ids.take(fid, f"poi-{len(points)}")
            points.append((item, None, point, {}))
            continue
        label = f"{item} role {role!r}" if not foreign else item
        if foreign:
            kind = {
                "route": "route",
                "obstacle": "known obstacle",
                "nogo": "no-go area",
                "geofence": "geofence",
            }[role]
            notes.append(interpreted(item, f"{gtype} without a role taken as a {kind}"))
        if extra:
            attrs["properties"] = extra
        if role == "route":
            if gtype != "LineString":
                raise MissionError.single(file, label, "geometry.type", "a route is a LineString")
            pts = _positions(geometry.get("coordinates"), file, label)
            per_wp = props.get("waypoints")
            if isinstance(per_wp, list) and len(per_wp) < len(pts):
                pts = pts[: len(per_wp)]  # a one-waypoint route was written twice
            waypoints = []
            for j, (lat, lon) in enumerate(pts):
                wp: dict[str, Any] = {"lat": lat, "lon": lon}
                if isinstance(per_wp, list) and j < len(per_wp) and isinstance(per_wp[j], dict):
                    wp = {**per_wp[j], **wp}
                waypoints.append(wp)
            priority = props.get("priority", len(routes))
            attrs["id"] = ids.take(fid, f"route-{len(routes)}")
            key = priority if isinstance(priority, int | float) else len(routes)
            routes.append((float(key), {**attrs, "waypoints": waypoints}))
            if len(routes) > MAX_ROUTES:
                total = sum(1 for _, f in flat if f["geometry"].get("type") == "LineString")
                raise MissionError.single(
                    file,
                    label,
                    "geometry",
                    f"route {len(routes)} of {total} LineStrings; a mission holds at most "
                    f"{MAX_ROUTES} routes (a primary and its backups): import fewer lines",
                )
        elif role in ("scan", "poi", "target", "rally"):
            if gtype != "Point":
                raise MissionError.single(file, label, "geometry.type", f"a {role} is a Point")
            lat, lon = _position(geometry.get("coordinates"), file, label)
            if role == "target":
                attrs["id"] = ids.take(fid, f"target-{len(world['targets'])}")
                world["targets"].append({**attrs, "lat": lat, "lon": lon})
            elif role == "rally":
                out["rally_points"].append({"lat": lat, "lon": lon})
            elif role == "poi":
                attrs["id"] = ids.take(fid, f"poi-{len(points)}")
                points.append((label, "poi", {**attrs, "lat": lat, "lon": lon}, {}))
            else:
                where = {"route": props.get("route"), "waypoint": props.get("waypoint")}
                points.append((label, "scan", {**attrs, "lat": lat, "lon": lon}, where))
        else:
            if gtype not in ("Polygon", "LineString") or (
                gtype == "LineString" and role != "obstacle"
            ):
                raise MissionError.single(file, label, "geometry.type", f"a {role} is a Polygon")
            if gtype == "LineString":
                pairs = _positions(geometry.get("coordinates"), file, label)
                area = [{"lat": a, "lon": b} for a, b in pairs]
                attrs["shape"] = "line"
            else:
                area = _ring(geometry, file, label, bool(props.get("ring_reversed")), notes)
            if role == "geofence":
                if "geofence" in out:
                    notes.append(dropped("a further polygon (the mission has one geofence)", item))
                    continue
                # The geofence has no name of its own: another tool's stays a foreign property.
                kept = {**attrs.pop("properties", {}), **attrs}
                out["geofence"] = {"points": area, **({"properties": kept} if kept else {})}
                continue
            if role == "survey":
                if attrs.pop("properties", None):  # a survey keeps no foreign properties
                    notes.append(dropped("properties of the survey area it does not use", label))
                out["survey"] = {**out.get("survey", {}), **attrs, "area": area}
                continue
            is_world = bool(props.get("world"))
            group = {
                "obstacle": world["obstacles"] if is_world else out["obstacles"],
                "nogo": out["nogo"],
                "hazard": world["hazards"],
                "interest": out["interest_areas"],
            }[role]
            attrs["id"] = ids.take(fid, f"{role}-{len(group)}")
            group.append({**attrs, "points": area})
    if not routes and not points and not (out["obstacles"] or out["nogo"] or "geofence" in out):
        raise MissionError.single(
            file, "document", "features", "no route (a LineString), Point or Polygon found"
        )
    if routes:
        routes.sort(key=lambda pair: pair[0])
        route_list = [route for _, route in routes]
        pois = _place_points(route_list, points, notes)
    else:
        route_list, pois = _points_only(points, options, notes)
    mission: dict[str, Any] = {
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION,
        "routes": route_list,
        **out,
        "world": world,
        "points_of_interest": pois,
    }
    placeholder_route(mission, notes)
    first = mission["routes"][0]["waypoints"][0]
    mission["origin"] = weed.get("origin") or {"lat": first["lat"], "lon": first["lon"]}
    for member in ("name", "description", "settings"):
        if member in weed:
            mission[member] = weed[member]
    return mission


def _points_only(
    points: list[tuple[str, str | None, dict[str, Any], dict[str, Any]]],
    options: ImportOptions,
    notes: list[Change],
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Take a file of Points only as the user chose (:mod:`._partial`); ``poi`` roles stay."""
    marked_pois = [point for _, marked, point, _ in points if marked == "poi"]
    others = []
    for _, marked, point, _ in points:
        if marked == "scan":
            scan = {k: v for k, v in point.items() if k not in ("lat", "lon", "name", "id")}
            others.append({**point, "scan": scan})
        elif marked is None:
            others.append(point)
    if not others:
        return [], marked_pois
    routes, pois = take_points(others, options, notes, "Points")
    return routes, [*marked_pois, *pois]


def _place_points(
    routes: list[dict[str, Any]],
    points: list[tuple[str, str | None, dict[str, Any], dict[str, Any]]],
    notes: list[Change],
) -> list[dict[str, Any]]:
    """Give scans to their waypoints and place the other points; return points of interest."""
    by_id = {str(route.get("id")): route for route in routes}
    pois: list[dict[str, Any]] = []
    placers: dict[int, PointPlacer] = {}

    def placer(route: dict[str, Any]) -> PointPlacer:
        if id(route) not in placers:
            placers[id(route)] = PointPlacer(route, pois, notes)
        return placers[id(route)]

    for where, marked, point, target in points:
        if marked == "poi":
            pois.append(point)
            continue
        if marked is None:
            placer(routes[0]).add(point, marked=None, where=where)
            continue
        scan = {k: v for k, v in point.items() if k not in ("lat", "lon", "name", "properties")}
        name = str(point.get("name", ""))
        route = by_id.get(str(target["route"]), routes[0])
        wps = route["waypoints"]
        index = target["waypoint"]
        if isinstance(index, int) and 0 <= index < len(wps):
            wps[index]["scan"] = scan  # our own file says whose scan it is
            if name:
                wps[index]["name"] = name
        else:
            stop = {"lat": point["lat"], "lon": point["lon"], "name": name, "scan": scan}
            placer(route).add(stop, marked="scan", where=where, report=False)
    for each in placers.values():
        each.finish()
    return pois
