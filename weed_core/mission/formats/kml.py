"""KML (and, through :mod:`.kmz`, KMZ): Placemarks with LineStrings, Points and Polygons.

Reading (defusedxml; namespaces ignored, so KML 2.1/2.2 and Google's both load): every
LineString becomes a route (in document order; the first is primary), every one of a
MultiGeometry too; a ``gx:Track`` (also inside ``gx:MultiTrack``) is read like a GPX track and
simplified the same way. A Polygon becomes a known obstacle or no-go area (the user's choice at
import, :class:`ImportOptions`). A Point becomes a scan stop when it is marked ``scan`` or lies
within 10 m of the primary route, else a point of interest (:mod:`._scans`). Without any line,
the Points in order are the route itself (a pin-dropped path). A Placemark's ExtendedData
``role`` (``route``, ``scan``, ``poi``, ``obstacle``, ``nogo``, ``geofence``, ``hazard``,
``target``, ``world``) overrides the default, which is how our own files come back with their
roles, ids and scan parameters. The import report says how each unmarked placemark was taken.

Writing: every route (a one-waypoint route as a Point, since a LineString needs two
positions), scan, point of interest, obstacle, no-go area, geofence and (marked ``world``) the
simulator's world, with ids and kinds in ExtendedData. Pauses, speeds, headings, settings and
rally points are not written.
"""

from __future__ import annotations

from typing import Any, Literal
from xml.etree.ElementTree import Element, SubElement, tostring

from weed_core.mission.errors import MissionError
from weed_core.mission.formats._common import (
    Change,
    ExportResult,
    ImportOptions,
    changed,
    check_latlon,
    dropped,
    interpreted,
    slug_id,
    validate_mission,
)
from weed_core.mission.formats._scans import place_point
from weed_core.mission.formats._xml import local, parse_xml, xml_safe
from weed_core.mission.formats.gpx import simplify_track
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


def _track(track: Element, file: str, label: str) -> list[tuple[float, float]]:
    """Read a ``gx:Track``: its ``gx:coord`` elements, each "lon lat alt"."""
    out = []
    for n, node in enumerate(e for e in track if local(e.tag) == "coord"):
        parts = (node.text or "").split()
        try:
            lon, lat = float(parts[0]), float(parts[1])
        except (ValueError, IndexError) as exc:
            raise MissionError.single(
                file, label, f"gx:coord[{n}]", f"expected lon lat alt, got {node.text!r:.40}"
            ) from exc
        check_latlon(lat, lon, file, label, f"gx:coord[{n}]")
        out.append((lat, lon))
    return out


class _Reader:
    """Collect a KML document's placemarks into the plain-data mission, noting each choice."""

    def __init__(self, file: str, notes: list[Change], options: ImportOptions) -> None:
        self.file, self.notes, self.options = file, notes, options
        self.routes: list[dict[str, Any]] = []
        self.points: list[tuple[str, str | None, dict[str, Any]]] = []  # where, role, point
        self.out: dict[str, Any] = {"obstacles": [], "nogo": []}
        self.world: dict[str, list[Any]] = {"obstacles": [], "hazards": [], "targets": []}

    def route(self, label: str, name: str, data: dict[str, Any], pairs: Any, part: int) -> None:
        """Add one route; parts of one placemark get -2, -3, ... on their id."""
        data = dict(data)
        data.pop("priority", None)
        base = data.pop("id", None) or slug_id(name, f"route-{len(self.routes)}")
        route_id = base if part == 0 else f"{base}-{part + 1}"
        waypoints = [{"lat": a, "lon": b} for a, b in pairs]
        self.routes.append({"id": route_id, "name": name, **data, "waypoints": waypoints})

    def area(
        self, label: str, role: str, name: str, data: dict[str, Any], pts: Any, is_world: bool
    ) -> None:
        """Add an obstacle, no-go area, hazard or the geofence."""
        if role == "geofence":
            self.out["geofence"] = {"points": pts}
            return
        groups = {
            "obstacle": self.world["obstacles"] if is_world else self.out["obstacles"],
            "nogo": self.out["nogo"],
            "hazard": self.world["hazards"],
        }
        if role not in groups:
            self.notes.append(dropped(f"role {role!r} is not one this planner knows", label))
            return
        data.setdefault("id", f"{role}-{len(groups[role])}")
        groups[role].append({**data, "name": name, "points": pts})

    def placemark(self, placemark: Element, label: str) -> None:
        """Read every geometry of one placemark (a MultiGeometry may hold many)."""
        file = self.file
        name_node = _child(placemark, "name")
        name = (name_node.text or "").strip()[:200] if name_node is not None else ""
        data = _extended(placemark)
        role = data.pop("role", None)
        is_world = data.pop("world", "") == "true"
        lines = _find_all(placemark, "LineString")
        tracks = _find_all(placemark, "Track")
        points = _find_all(placemark, "Point")
        polygons = _find_all(placemark, "Polygon")
        taken = False
        if role in (None, "route"):
            paths = [_coords(line, file, label) for line in lines]
            for track in tracks:
                raw = _track(track, file, label)
                if not raw:
                    continue
                kept = simplify_track(raw)
                if len(kept) < len(raw):
                    self.notes.append(
                        changed(label, f"gx:Track simplified from {len(raw)} to {len(kept)} points")
                    )
                paths.append(kept)
            if role == "route" and not paths and points:
                paths = [_coords(points[0], file, label)[:1]]  # our one-waypoint route
                points = []
            for k, path in enumerate(paths):
                self.route(label, name, data, path, k)
            if paths and role is None:
                what = "LineString" if lines else "gx:Track"
                many = f" ({len(paths)} of them)" if len(paths) > 1 else ""
                self.notes.append(interpreted(label, f"{what}{many} taken as route(s)"))
            taken = bool(paths)
        elif role == "obstacle" and lines and not polygons:
            for line in lines:
                pts = _points(_coords(line, file, label))
                self.area(label, "obstacle", name, {**data, "shape": "line"}, pts, is_world)
            return
        if role in (None, "scan", "poi", "target"):
            for k, point in enumerate(points):
                ((lat, lon),) = _coords(point, file, label)[:1]
                where = label if len(points) == 1 else f"{label} Point[{k}]"
                if role == "target":
                    target = {**data, "name": name, "lat": lat, "lon": lon}
                    target.setdefault("id", f"target-{len(self.world['targets'])}")
                    self.world["targets"].append(target)
                    continue
                scan = {key: data[key] for key in _SCAN_FIELDS if key in data}
                poi = {"lat": lat, "lon": lon, "name": name, "scan": scan or None}
                if role == "poi" and "id" in data:
                    poi["id"] = data["id"]
                self.points.append((where, role, poi))
            taken = taken or bool(points)
        if polygons and role not in ("route", "scan", "poi", "target"):
            area_role = role or self.options.polygons
            for polygon in polygons:
                outer = _child_geometry(polygon, "outerBoundaryIs")
                pts = _points(_coords(outer, file, label))
                if _child_geometry(polygon, "innerBoundaryIs") is not None:
                    self.notes.append(dropped("holes (only the outer boundary is kept)", label))
                self.area(label, area_role, name, dict(data), pts, is_world)
            if role is None:
                kind = "obstacle(s)" if area_role == "obstacle" else "no-go area(s)"
                self.notes.append(interpreted(label, f"Polygon taken as known {kind}"))
            taken = True
        if not taken:
            self.notes.append(
                dropped(f"no LineString, gx:Track, Point or Polygon for role {role!r}", label)
            )


def read_kml(
    root: Element, file: str, notes: list[Change], options: ImportOptions | None = None
) -> dict[str, Any]:
    """Build the plain-data mission of a parsed KML document."""
    if local(root.tag) != "kml":
        raise MissionError.single(
            file, "document", "", f"root element is {local(root.tag)!r}, not kml"
        )
    reader = _Reader(file, notes, options or ImportOptions())
    for i, placemark in enumerate(_find_all(root, "Placemark")):
        reader.placemark(placemark, f"Placemark[{i}]")
    routes = reader.routes
    pois: list[dict[str, Any]] = []
    if not routes:
        if not reader.points:
            raise MissionError.single(
                file, "document", "", "no LineString, gx:Track or Point placemark found"
            )
        notes.append(interpreted("", "no LineString: the Points form the route, in document order"))
        waypoints = []
        for _, _, point in reader.points:
            wp = {"lat": point["lat"], "lon": point["lon"], "name": point["name"]}
            if point["scan"] is not None:
                wp["scan"] = point["scan"]
            waypoints.append(wp)
        routes.append({"id": "primary", "waypoints": waypoints})
    else:
        for where, role, point in reader.points:
            marked: Literal["scan", "poi"] | None = (
                "scan" if role == "scan" else "poi" if role == "poi" else None
            )
            if marked == "scan" and point["scan"] is None:
                point["scan"] = {}
            place_point(
                routes[0],
                point,
                marked=marked,
                where=where,
                pois=pois,
                notes=notes,
                report=role is None,
            )
    first = routes[0]["waypoints"][0]
    document = next(iter(_find_all(root, "Document")), None)
    doc_name = _child(document, "name") if document is not None else None
    return {
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION,
        "name": ((doc_name.text or "").strip() if doc_name is not None else "")[:200] or "untitled",
        "origin": {"lat": first["lat"], "lon": first["lon"]},
        "routes": routes,
        **reader.out,
        "world": reader.world,
        "points_of_interest": pois,
    }


def _child_geometry(element: Element | None, name: str) -> Element | None:
    if element is None:
        return None
    found = _find_all(element, name)
    return found[0] if found else None


def read(
    data: bytes,
    file: str,
    notes: list[Change] | None = None,
    options: ImportOptions | None = None,
) -> Mission:
    """Read a KML document."""
    doc = read_kml(parse_xml(data, file), file, notes if notes is not None else [], options)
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


def to_kml(mission: Mission) -> tuple[bytes, list[Change]]:
    """Build the KML document bytes and the list of what it cannot hold."""
    root = Element("kml", xmlns=KML_NS)
    doc = SubElement(root, "Document")
    _text(doc, "name", mission.name)
    for priority, route in enumerate(mission.routes):
        speed = route.speed if isinstance(route.speed, str) else None
        pm = _placemark(
            doc, route.name, {"role": "route", "id": route.id, "priority": priority, "speed": speed}
        )
        if len(route.waypoints) == 1:  # a LineString needs two positions: write the Point
            wp = route.waypoints[0]
            _text(SubElement(pm, "Point"), "coordinates", _coord_text([(wp.lat, wp.lon)]))
        else:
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
    for poi in mission.points_of_interest:
        scan = {k: getattr(poi.scan, k) for k in _SCAN_FIELDS} if poi.scan else {}
        pm = _placemark(doc, poi.name, {"role": "poi", "id": poi.id, **scan})
        _text(SubElement(pm, "Point"), "coordinates", _coord_text([(poi.lat, poi.lon)]))
    lost: list[str] = []
    if any(w.scan for r in mission.backups for w in r.waypoints):
        lost.append("scans on backup routes (KML scan points attach to the primary route)")
    if any(
        w.pause_s or w.heading or w.speed_mps or w.name for r in mission.routes for w in r.waypoints
    ):
        lost.append("waypoint names, pauses, heading modes and speeds")
    if any(not isinstance(r.speed, str) or r.heading.mode != "along_track" for r in mission.routes):
        lost.append("numeric route speeds and route heading modes")
    if mission.rally_points:
        lost.append("rally points")
    lost.append("mission origin (the first waypoint becomes it), description and settings")
    body = tostring(root, encoding="utf-8", xml_declaration=True)
    return body, [dropped(what) for what in lost]


def write(mission: Mission) -> ExportResult:
    """Write KML."""
    body, dropped = to_kml(mission)
    return ExportResult(body, MEDIA_TYPE, ".kml", dropped)
