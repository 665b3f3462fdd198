"""Read KML placemarks into the plain-data mission (see :mod:`.kml` for what becomes what)."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any, Literal
from xml.etree.ElementTree import Element

from weed_core.mission.errors import MissionError
from weed_core.mission.formats._common import (
    Change,
    ImportOptions,
    changed,
    check_latlon,
    dropped,
    interpreted,
    slug_id,
)
from weed_core.mission.formats._partial import placeholder_route, take_points
from weed_core.mission.formats._scans import PointPlacer
from weed_core.mission.formats._xml import local
from weed_core.mission.formats.gpx import _unique_id, simplify_track
from weed_core.mission.model import FORMAT_NAME, FORMAT_VERSION

SCAN_FIELDS = ("sweep_deg", "center_deg", "rate_deg_s", "frame_step_deg")
_NUMBER_FIELDS = {*SCAN_FIELDS, "width_m", "height_m", "size_m", "priority"}
# The ExtendedData our writer puts on each role; any other Data (another tool's "type",
# "Category", "Distance") is kept as the item's foreign properties, never as a model field.
_KML_FIELDS: dict[str, set[str]] = {
    "route": {"id", "speed", "priority"},
    "scan": set(SCAN_FIELDS),
    "poi": {"id", *SCAN_FIELDS},
    "target": {"id", "kind", "size_m", "height_m"},
    "obstacle": {"id", "kind", "shape", "width_m", "height_m"},
    "nogo": {"id"},
    "geofence": set(),
    "hazard": {"id", "kind"},
}


def _child(element: Element, name: str) -> Element | None:
    for c in element:
        if local(c.tag) == name:
            return c
    return None


def _find_all(element: Element, name: str) -> list[Element]:
    return [e for e in element.iter() if local(e.tag) == name]


def _first(element: Element | None, name: str) -> Element | None:
    """Return the first element named ``name`` in ``element``'s subtree, itself included."""
    if element is None:
        return None
    return next((e for e in element.iter() if local(e.tag) == name), None)


def _lat_lons(
    tuples: Iterable[str], sep: str | None, file: str, label: str, field: str, form: str
) -> list[tuple[float, float]]:
    """Parse "lon<sep>lat[<sep>alt]" texts into checked (lat, lon) pairs.

    An unreadable or out-of-range tuple is a MissionError naming the placemark ``label`` and
    ``field[n]``; ``form`` says in its message what was expected.
    """
    out = []
    for n, text in enumerate(tuples):
        parts = text.split(sep)
        try:
            lon, lat = float(parts[0]), float(parts[1])
        except (ValueError, IndexError) as exc:
            raise MissionError.single(
                file, label, f"{field}[{n}]", f"expected {form}, got {text[:40]!r}"
            ) from exc
        check_latlon(lat, lon, file, label, f"{field}[{n}]")
        out.append((lat, lon))
    return out


def _coords(element: Element | None, file: str, label: str) -> list[tuple[float, float]]:
    """Read the ``coordinates`` below ``element``: whitespace-separated "lon,lat[,alt]"."""
    node = _first(element, "coordinates")
    text = "" if node is None else (node.text or "")
    if not text.strip():
        raise MissionError.single(file, label, "coordinates", "missing coordinates")
    return _lat_lons(text.split(), ",", file, label, "coordinates", "lon,lat[,alt]")


def _has_coords(element: Element | None) -> bool:
    """Tell whether a geometry holds coordinates (Google's Location History leaves some empty)."""
    node = _first(element, "coordinates")
    return node is not None and bool((node.text or "").strip())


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
    coords = [e.text or "" for e in track if local(e.tag) == "coord"]
    return _lat_lons(coords, None, file, label, "gx:coord", "lon lat alt")


class _Reader:
    """Collect a KML document's placemarks into the plain-data mission, noting each choice."""

    def __init__(self, file: str, notes: list[Change], options: ImportOptions) -> None:
        self.file, self.notes, self.options = file, notes, options
        self.routes: list[dict[str, Any]] = []
        self.points: list[tuple[str, str | None, dict[str, Any]]] = []  # where, role, point
        self.out: dict[str, Any] = {"obstacles": [], "nogo": []}
        self.world: dict[str, list[Any]] = {"obstacles": [], "hazards": [], "targets": []}
        self.used: set[str] = set()  # ids handed out: two Placemarks may share a name
        self.empty = 0  # geometries left out for having no coordinates

    def unique(self, wanted: str | None, fallback: str) -> str:
        """Return a valid id not used yet in this document (``-2``, ``-3``... on a repeat)."""
        return _unique_id(wanted, fallback, self.used)

    def route(self, label: str, name: str, data: dict[str, Any], pairs: Any, part: int) -> None:
        """Add one route; parts of one placemark get -2, -3, ... on their id."""
        data = dict(data)
        data.pop("priority", None)
        base = data.pop("id", None) or slug_id(name, f"route-{len(self.routes)}")
        route_id = self.unique(base if part == 0 else f"{base}-{part + 1}", "route")
        waypoints = [{"lat": a, "lon": b} for a, b in pairs]
        self.routes.append({"id": route_id, "name": name, **data, "waypoints": waypoints})

    def area(
        self, label: str, role: str, name: str, data: dict[str, Any], pts: Any, is_world: bool
    ) -> None:
        """Add an obstacle, no-go area, hazard or the geofence."""
        if role == "geofence":
            if "geofence" in self.out:
                self.notes.append(
                    dropped("a further polygon (the mission has one geofence)", label)
                )
                return
            self.out["geofence"] = {"points": pts}
            if data.get("properties"):
                self.out["geofence"]["properties"] = data["properties"]
            return
        groups = {
            "obstacle": self.world["obstacles"] if is_world else self.out["obstacles"],
            "nogo": self.out["nogo"],
            "hazard": self.world["hazards"],
        }
        if role not in groups:
            self.notes.append(dropped(f"role {role!r} is not one this planner knows", label))
            return
        data["id"] = self.unique(data.get("id"), f"{role}-{len(groups[role])}")
        groups[role].append({**data, "name": name, "points": pts})

    def usable(self, geometries: list[Element], kind: str, label: str) -> list[Element]:
        """Leave out geometries without coordinates, saying so; a file is not refused for one."""
        kept = [g for g in geometries if _has_coords(g)]
        if len(kept) < len(geometries):
            empty = len(geometries) - len(kept)
            self.notes.append(dropped(f"{empty} {kind}(s) without coordinates", label))
            self.empty += 1
        return kept

    def placemark(self, placemark: Element, label: str) -> None:
        """Read every geometry of one placemark (a MultiGeometry may hold many)."""
        file = self.file
        name_node = _child(placemark, "name")
        name = (name_node.text or "").strip()[:200] if name_node is not None else ""
        data = _extended(placemark)
        role = data.pop("role", None)
        is_world = data.pop("world", "") == "true"
        known = _KML_FIELDS.get(str(role), set())
        foreign = {k: v for k, v in data.items() if k not in known}
        data = {k: v for k, v in data.items() if k in known}
        if foreign:
            data["properties"] = foreign
        empties = self.empty
        lines = self.usable(_find_all(placemark, "LineString"), "LineString", label)
        tracks = _find_all(placemark, "Track")
        points = self.usable(_find_all(placemark, "Point"), "Point", label)
        polygons = self.usable(_find_all(placemark, "Polygon"), "Polygon", label)
        taken = False
        places = [_coords(point, file, label)[0] for point in points]
        if role in (None, "route"):
            paths = [_coords(line, file, label) for line in lines]
            for track in tracks:
                raw = _track(track, file, label)
                if not raw:
                    continue
                if len(raw) == 1 and role is None:
                    places.append(raw[0])  # a place, not a path (Location History's visits)
                    continue
                kept = simplify_track(raw)
                if len(kept) < len(raw):
                    self.notes.append(
                        changed(label, f"gx:Track simplified from {len(raw)} to {len(kept)} points")
                    )
                paths.append(kept)
            if role == "route" and not paths and places:
                paths = [places[:1]]  # our one-waypoint route
                places = []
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
            for k, (lat, lon) in enumerate(places):
                where = label if len(places) == 1 else f"{label} Point[{k}]"
                if role == "target":
                    target = {**data, "name": name, "lat": lat, "lon": lon}
                    target["id"] = self.unique(
                        data.get("id"), f"target-{len(self.world['targets'])}"
                    )
                    self.world["targets"].append(target)
                    continue
                scan = {key: data[key] for key in SCAN_FIELDS if key in data}
                poi = {"lat": lat, "lon": lon, "name": name, "scan": scan or None}
                poi["id"] = self.unique(data.get("id") or name, f"poi-{len(self.points)}")
                if data.get("properties"):
                    poi["properties"] = data["properties"]
                self.points.append((where, role, poi))
            taken = taken or bool(places)
        if polygons and role not in ("route", "scan", "poi", "target"):
            area_role = role or self.options.polygons
            for polygon in polygons:
                outer = _first(polygon, "outerBoundaryIs")
                pts = _points(_coords(outer, file, label))
                if _first(polygon, "innerBoundaryIs") is not None:
                    self.notes.append(dropped("holes (only the outer boundary is kept)", label))
                self.area(label, area_role, name, dict(data), pts, is_world)
            if role is None:
                kind = {"obstacle": "known obstacle(s)", "nogo": "known no-go area(s)"}
                taken_as = kind.get(area_role, "the geofence")
                self.notes.append(interpreted(label, f"Polygon taken as {taken_as}"))
            taken = True
        if not taken and self.empty == empties:  # an empty one was noted already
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
    areas = reader.out["obstacles"] or reader.out["nogo"] or "geofence" in reader.out
    if not routes and not reader.points and not areas:
        raise MissionError.single(
            file, "document", "", "no LineString, gx:Track, Point or Polygon placemark found"
        )
    if not routes and reader.points:
        points = [point for _, _, point in reader.points]
        routes, pois = take_points(points, reader.options, notes, "Points")
    elif routes:
        placer = PointPlacer(routes[0], pois, notes)
        for where, role, point in reader.points:
            marked: Literal["scan", "poi"] | None = (
                "scan" if role == "scan" else "poi" if role == "poi" else None
            )
            if marked == "scan" and point["scan"] is None:
                point["scan"] = {}
            placer.add(point, marked=marked, where=where, report=role is None)
        placer.finish()
    document = _first(root, "Document")
    doc_name = _child(document, "name") if document is not None else None
    mission: dict[str, Any] = {
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION,
        "name": ((doc_name.text or "").strip() if doc_name is not None else "")[:200] or "untitled",
        "routes": routes,
        **reader.out,
        "world": reader.world,
        "points_of_interest": pois,
    }
    placeholder_route(mission, notes)
    first = mission["routes"][0]["waypoints"][0]
    mission["origin"] = {"lat": first["lat"], "lon": first["lon"]}
    return mission
