"""KML (and, through :mod:`.kmz`, KMZ): Placemarks with LineStrings, Points and Polygons.

Reading (defusedxml; namespaces ignored, so KML 2.1/2.2 and Google's both load): a LineString
becomes a route (in document order; the first is primary), a Polygon an obstacle, a Point a
scan inserted into the primary route's nearest leg. Without any LineString, the Points in order
are the route itself (a pin-dropped path). A Placemark's ExtendedData ``role`` (``route``,
``scan``, ``obstacle``, ``nogo``, ``geofence``, ``hazard``, ``target``, ``world``) overrides
the default, which is how our own files come back with their roles, ids and scan parameters.

Writing: every route, scan, obstacle, no-go area, geofence and (marked ``world``) the
simulator's world, with ids and kinds in ExtendedData. Pauses, speeds, headings, settings and
rally points are not written.
"""

from __future__ import annotations

from typing import Any
from xml.etree.ElementTree import Element, SubElement, tostring

from weed_core.mission.errors import MissionError
from weed_core.mission.formats._common import ExportResult, check_latlon, validate_mission
from weed_core.mission.formats._scans import attach_scan
from weed_core.mission.formats._xml import local, parse_xml, xml_safe
from weed_core.mission.model import FORMAT_NAME, FORMAT_VERSION, LatLon, Mission

MEDIA_TYPE = "application/vnd.google-earth.kml+xml"
KML_NS = "http://www.opengis.net/kml/2.2"
_SCAN_FIELDS = ("sweep_deg", "center_deg", "rate_deg_s", "frame_step_deg")
_NUMBER_FIELDS = {*_SCAN_FIELDS, "width_m", "height_m", "size_m", "priority"}


# --- reading ------------------------------------------------------------------------------


def _child(element: Element, name: str) -> Element | None:
    for c in element:
        if local(c.tag) == name:
            return c
    return None


def _find_all(element: Element, name: str) -> list[Element]:
    return [e for e in element.iter() if local(e.tag) == name]


def _coords(element: Element | None, file: str, label: str) -> list[tuple[float, float]]:
    node = None if element is None else next(iter(_find_all(element, "coordinates")), None)
    if node is None or not (node.text or "").strip():
        raise MissionError.single(file, label, "coordinates", "missing coordinates")
    out = []
    for n, tuple_text in enumerate((node.text or "").split()):
        parts = tuple_text.split(",")
        try:
            lon, lat = float(parts[0]), float(parts[1])
        except (ValueError, IndexError) as exc:
            raise MissionError.single(
                file, label, f"coordinates[{n}]", f"expected lon,lat[,alt], got {tuple_text[:40]!r}"
            ) from exc
        check_latlon(lat, lon, file, label, f"coordinates[{n}]")
        out.append((lat, lon))
    return out


def _extended(placemark: Element) -> dict[str, Any]:
    data: dict[str, Any] = {}
    for node in _find_all(placemark, "Data"):
        key = node.get("name")
        value = _child(node, "value")
        if key and value is not None:
            text = (value.text or "").strip()
            if key in _NUMBER_FIELDS:
                try:
                    data[key] = float(text)
                except ValueError:
                    data[key] = text  # the model will say it is not a number
            else:
                data[key] = text
    return data


def _points(pairs: list[tuple[float, float]]) -> list[dict[str, float]]:
    if len(pairs) > 1 and pairs[0] == pairs[-1]:
        pairs = pairs[:-1]
    return [{"lat": lat, "lon": lon} for lat, lon in pairs]


def read_kml(root: Element, file: str, notes: list[str]) -> dict[str, Any]:
    """Build the plain-data mission of a parsed KML document."""
    if local(root.tag) != "kml":
        raise MissionError.single(
            file, "document", "", f"root element is {local(root.tag)!r}, not kml"
        )
    routes: list[dict[str, Any]] = []
    points: list[tuple[dict[str, Any], float, float, str]] = []
    out: dict[str, Any] = {"obstacles": [], "nogo": []}
    world: dict[str, list[Any]] = {"obstacles": [], "hazards": [], "targets": []}
    for i, placemark in enumerate(_find_all(root, "Placemark")):
        label = f"Placemark[{i}]"
        name_node = _child(placemark, "name")
        name = (name_node.text or "").strip()[:200] if name_node is not None else ""
        data = _extended(placemark)
        role = data.pop("role", None)
        is_world = data.pop("world", "") == "true"
        line, point = _child_geometry(placemark, "LineString"), _child_geometry(placemark, "Point")
        polygon = _child_geometry(placemark, "Polygon")
        if line is not None and role in (None, "route"):
            data.pop("priority", None)
            # a route keeps a last point equal to its first: a loop is a real route
            waypoints = [{"lat": a, "lon": b} for a, b in _coords(line, file, label)]
            routes.append(
                {
                    "id": data.pop("id", f"route-{len(routes)}"),
                    "name": name,
                    **data,
                    "waypoints": waypoints,
                }
            )
        elif point is not None and role in (None, "scan"):
            ((lat, lon),) = _coords(point, file, label)[:1]
            points.append(({k: data[k] for k in _SCAN_FIELDS if k in data}, lat, lon, name))
        elif point is not None and role == "target":
            ((lat, lon),) = _coords(point, file, label)[:1]
            data.setdefault("id", f"target-{len(world['targets'])}")
            world["targets"].append({**data, "name": name, "lat": lat, "lon": lon})
        elif polygon is not None or (line is not None and role == "obstacle"):
            outer = _child_geometry(polygon, "outerBoundaryIs") if polygon is not None else line
            pts = _points(_coords(outer, file, label))
            if polygon is not None and _child_geometry(polygon, "innerBoundaryIs") is not None:
                notes.append(f"{label}: holes dropped (only the outer boundary is kept)")
            if line is not None and polygon is None:
                data["shape"] = "line"
            role = role or "obstacle"
            if role == "geofence":
                out["geofence"] = {"points": pts}
                continue
            groups = {
                "obstacle": world["obstacles"] if is_world else out["obstacles"],
                "nogo": out["nogo"],
                "hazard": world["hazards"],
            }
            if role not in groups:
                notes.append(f"{label}: role {role!r} ignored")
                continue
            data.setdefault("id", f"{role}-{len(groups[role])}")
            groups[role].append({**data, "name": name, "points": pts})
        else:
            notes.append(f"{label}: ignored (no LineString, Point or Polygon for role {role!r})")
    if not routes:
        if not points:
            raise MissionError.single(
                file, "document", "", "no LineString or Point placemark found"
            )
        notes.append("no LineString: the Points form the route, in document order")
        routes.append(
            {
                "id": "primary",
                "waypoints": [
                    {"lat": lat, "lon": lon, "name": name, **({"scan": scan} if scan else {})}
                    for scan, lat, lon, name in points
                ],
            }
        )
    else:
        for scan, lat, lon, name in points:
            attach_scan(routes[0]["waypoints"], lat, lon, scan, name)
    first = routes[0]["waypoints"][0]
    document = next(iter(_find_all(root, "Document")), None)
    doc_name = _child(document, "name") if document is not None else None
    return {
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION,
        "name": ((doc_name.text or "").strip() if doc_name is not None else "")[:200] or "untitled",
        "origin": {"lat": first["lat"], "lon": first["lon"]},
        "routes": routes,
        **out,
        "world": world,
    }


def _child_geometry(element: Element | None, name: str) -> Element | None:
    if element is None:
        return None
    found = _find_all(element, name)
    return found[0] if found else None


def read(data: bytes, file: str, notes: list[str] | None = None) -> Mission:
    """Read a KML document."""
    doc = read_kml(parse_xml(data, file), file, notes if notes is not None else [])
    return validate_mission(doc, file)


# --- writing ------------------------------------------------------------------------------


def _text(parent: Element, tag: str, text: str) -> Element:
    node = SubElement(parent, tag)
    node.text = xml_safe(text)
    return node


def _placemark(parent: Element, name: str, data: dict[str, Any]) -> Element:
    pm = SubElement(parent, "Placemark")
    _text(pm, "name", name)
    ext = SubElement(pm, "ExtendedData")
    for key, value in data.items():
        if value is None:
            continue
        node = SubElement(ext, "Data", name=key)
        _text(node, "value", value if isinstance(value, str) else repr(value))
    return pm


def _coord_text(points: list[tuple[float, float]]) -> str:
    return " ".join(f"{lon!r},{lat!r},0" for lat, lon in points)


def _line(pm: Element, points: list[tuple[float, float]]) -> None:
    _text(SubElement(pm, "LineString"), "coordinates", _coord_text(points))


def _polygon(pm: Element, points: tuple[LatLon, ...]) -> None:
    ring = [(p.lat, p.lon) for p in points] + [(points[0].lat, points[0].lon)]
    boundary = SubElement(SubElement(pm, "Polygon"), "outerBoundaryIs")
    _text(SubElement(boundary, "LinearRing"), "coordinates", _coord_text(ring))


def _area(doc: Element, role: str, item: Any, world: bool) -> None:
    fields = {k: getattr(item, k, None) for k in ("id", "kind", "width_m", "height_m")}
    fields = {"role": role, **fields, "world": "true" if world else None}
    pm = _placemark(doc, getattr(item, "name", ""), fields)
    if getattr(item, "shape", "polygon") == "line":
        _line(pm, [(p.lat, p.lon) for p in item.points])
    else:
        _polygon(pm, item.points)


def to_kml(mission: Mission) -> tuple[bytes, list[str]]:
    """Build the KML document bytes and the list of what it cannot hold."""
    root = Element("kml", xmlns=KML_NS)
    doc = SubElement(root, "Document")
    _text(doc, "name", mission.name)
    for priority, route in enumerate(mission.routes):
        speed = route.speed if isinstance(route.speed, str) else None
        pm = _placemark(
            doc, route.name, {"role": "route", "id": route.id, "priority": priority, "speed": speed}
        )
        _line(pm, [(w.lat, w.lon) for w in route.waypoints])
    for wp in mission.primary.waypoints:
        if wp.scan is not None:
            scan = {k: getattr(wp.scan, k) for k in _SCAN_FIELDS}
            pm = _placemark(doc, wp.name, {"role": "scan", **scan})
            _text(SubElement(pm, "Point"), "coordinates", _coord_text([(wp.lat, wp.lon)]))
    for ob in mission.obstacles:
        _area(doc, "obstacle", ob, False)
    for area in mission.nogo:
        _area(doc, "nogo", area, False)
    if mission.geofence is not None:
        _area(doc, "geofence", mission.geofence, False)
    for ob in mission.world.obstacles:
        _area(doc, "obstacle", ob, True)
    for hazard in mission.world.hazards:
        _area(doc, "hazard", hazard, True)
    for t in mission.world.targets:
        pm = _placemark(
            doc,
            t.name,
            {
                "role": "target",
                "id": t.id,
                "kind": t.kind,
                "size_m": t.size_m,
                "height_m": t.height_m,
            },
        )
        _text(SubElement(pm, "Point"), "coordinates", _coord_text([(t.lat, t.lon)]))
    dropped: list[str] = []
    if any(w.scan for r in mission.backups for w in r.waypoints):
        dropped.append("scans on backup routes (KML scan points attach to the primary route)")
    if any(
        w.pause_s or w.heading or w.speed_mps or w.name for r in mission.routes for w in r.waypoints
    ):
        dropped.append("waypoint names, pauses, heading modes and speeds")
    if any(not isinstance(r.speed, str) or r.heading.mode != "along_track" for r in mission.routes):
        dropped.append("numeric route speeds and route heading modes")
    if mission.rally_points:
        dropped.append("rally points")
    dropped.append("mission origin (the first waypoint becomes it), description and settings")
    body = tostring(root, encoding="utf-8", xml_declaration=True)
    return body, dropped


def write(mission: Mission) -> ExportResult:
    """Write KML."""
    body, dropped = to_kml(mission)
    return ExportResult(body, MEDIA_TYPE, ".kml", dropped)
