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
roles, ids and scan parameters; any other ExtendedData (another tool's ``type``, ``Category``)
is kept as the item's foreign properties. Placemarks of one name get ids ``-2``, ``-3``...;
geometries without coordinates are left out with a note. The import report says how each
unmarked placemark was taken.

Writing: every route (a one-waypoint route as a Point, since a LineString needs two
positions), scan, point of interest, obstacle, no-go area, geofence and (marked ``world``) the
simulator's world, with ids and kinds in ExtendedData. Pauses, speeds, headings, settings and
rally points are not written.
"""

from __future__ import annotations

from typing import Any
from xml.etree.ElementTree import Element, SubElement, tostring

from weed_core.mission.formats._common import (
    Change,
    ExportResult,
    ImportOptions,
    dropped,
    validate_mission,
)
from weed_core.mission.formats._kml_read import SCAN_FIELDS, read_kml
from weed_core.mission.formats._xml import parse_xml, xml_safe
from weed_core.mission.model import LatLon, Mission

MEDIA_TYPE = "application/vnd.google-earth.kml+xml"
KML_NS = "http://www.opengis.net/kml/2.2"


# --- reading ------------------------------------------------------------------------------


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
            scan = {k: getattr(wp.scan, k) for k in SCAN_FIELDS}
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
        scan = {k: getattr(poi.scan, k) for k in SCAN_FIELDS} if poi.scan else {}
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
