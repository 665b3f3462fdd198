"""Write the foreign-file corpus beside this script with the other tools' own libraries.

Run: ``python tests/data/formats/foreign/make_corpus.py`` (``tests/mission/test_formats_foreign.py``
checks that the committed files are what this writes). GPX comes from gpxpy, KML from simplekml
(MultiGeometry, gx:Track, gx:MultiTrack), GeoJSON geometries from shapely's ``mapping`` (every
RFC 7946 kind), QGC plans in QGC's own key layout and default speeds (current and both older
item layouts), WPL rows separated by spaces as some ArduPilot test missions are.

Every position is derived from the constants below so the tests can assert them numerically.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import gpxpy.gpx
import simplekml
import simplekml.base
from shapely.geometry import (
    GeometryCollection,
    LineString,
    MultiLineString,
    MultiPoint,
    MultiPolygon,
    Point,
    Polygon,
    mapping,
)

HERE = Path(__file__).resolve().parent
LAT0, LON0 = 51.18, -2.03  # near Copehill Down
STEP = 0.001  # degrees between route points (about 111 m north, 70 m east)
ROUTE = [(LAT0 + i * STEP, LON0 + (i % 2) * STEP) for i in range(5)]  # (lat, lon)
FAR = (LAT0 + 0.114, LON0)  # about 12.7 km north of the route
NEAR = (ROUTE[1][0] + 0.00003, ROUTE[1][1])  # about 3.3 m north of a route point
HOME = (LAT0 - 0.0018, LON0)  # 200 m south of the first waypoint
RECTANGLE = [
    (LAT0 + 0.0005, LON0 + 0.002),
    (LAT0 + 0.0005, LON0 + 0.003),
    (LAT0 + 0.0015, LON0 + 0.003),
    (LAT0 + 0.0015, LON0 + 0.002),
]


def _lonlat(points: list[tuple[float, float]]) -> list[tuple[float, float]]:
    return [(lon, lat) for lat, lon in points]


def gpx_far_waypoints() -> str:
    """A gpxpy track along ROUTE with one far waypoint, one near and one marked scan."""
    doc = gpxpy.gpx.GPX()
    doc.creator = "gpxpy"
    track = gpxpy.gpx.GPXTrack(name="patrol")
    segment = gpxpy.gpx.GPXTrackSegment()
    for lat, lon in ROUTE:
        segment.points.append(gpxpy.gpx.GPXTrackPoint(lat, lon, elevation=120.0))
    track.segments.append(segment)
    doc.tracks.append(track)
    doc.waypoints.append(gpxpy.gpx.GPXWaypoint(*FAR, name="summit"))
    doc.waypoints.append(gpxpy.gpx.GPXWaypoint(*NEAR, name="gate"))
    doc.waypoints.append(gpxpy.gpx.GPXWaypoint(FAR[0], FAR[1] + 0.01, name="look", type="scan"))
    return doc.to_xml(version="1.1")


def kml_multigeometry() -> str:
    """A simplekml document: 10 lines in one MultiGeometry, gx:Track, gx:MultiTrack, more."""
    # simplekml numbers elements from a process-wide counter; restart it so the file does not
    # depend on what else made KML in this process (the staleness test runs among others).
    simplekml.base.Kmlable._globalid = 0
    kml = simplekml.Kml(name="Survey lines")
    multi = kml.newmultigeometry(name="ten lines")
    for k in range(10):
        lat = LAT0 + k * STEP
        multi.newlinestring(coords=[(LON0, lat), (LON0 + 2 * STEP, lat)])
    track = kml.newgxtrack(name="walked")
    track.newgxcoord([(lon, lat, 100.0) for lat, lon in ROUTE])
    track.newwhen([f"2024-05-01T10:0{i}:00Z" for i in range(len(ROUTE))])
    multitrack = kml.newgxmultitrack(name="two walks")
    for k in range(2):
        part = multitrack.newgxtrack()
        part.newgxcoord([(LON0 + 0.01 * (k + 1), LAT0 + i * STEP, 0.0) for i in range(3)])
        part.newwhen([f"2024-05-02T1{k}:0{i}:00Z" for i in range(3)])
    kml.newpolygon(name="pond", outerboundaryis=_lonlat([*RECTANGLE, RECTANGLE[0]]))
    kml.newpoint(name="far pin", coords=[(FAR[1], FAR[0])])
    kml.newpoint(name="near pin", coords=[(LON0 + 0.0001, LAT0 + 0.00002)])
    return str(kml.kml())


def _simple(
    command: int, params: list[float | None], frame: int = 3, seq: int = 1
) -> dict[str, Any]:
    """One SimpleItem as QGC 4.x saves it (keys in QGC's order of meaning, altitude keys set)."""
    item: dict[str, Any] = {
        "AMSLAltAboveTerrain": None,
        "Altitude": params[6],
        "AltitudeMode": 1,
        "autoContinue": True,
        "command": command,
        "doJumpId": seq,
        "frame": frame,
        "params": params,
        "type": "SimpleItem",
    }
    if frame == 2:  # a command without a position carries no altitude keys
        for key in ("AMSLAltAboveTerrain", "Altitude", "AltitudeMode"):
            item.pop(key)
    return item


def _plan(mission: dict[str, Any], fence: dict[str, Any], rally: list[list[float]]) -> str:
    doc = {
        "fileType": "Plan",
        "geoFence": {"version": 2, **fence},
        "groundStation": "QGroundControl",
        "mission": mission,
        "rallyPoints": {"points": rally, "version": 2},
        "version": 1,
    }
    return json.dumps(doc, indent=4) + "\n"


def qgc_rover_plan() -> str:
    """A rover plan with QGC's default speeds (15 / 5), a 15 m/s DO_CHANGE_SPEED, fences."""
    items = [_simple(16, [0, 0, 0, None, *ROUTE[0], 50.0], seq=1)]
    items.append(_simple(178, [1, 15, -1, 0, 0, 0, 0], frame=2, seq=2))
    items += [_simple(16, [0, 0, 0, None, *p, 50.0], seq=3 + i) for i, p in enumerate(ROUTE[1:3])]
    items.append(_simple(19, [20, 0, 10, None, *ROUTE[3], 50.0], seq=5))
    items.append(_simple(20, [0, 0, 0, 0, 0, 0, 0], frame=2, seq=6))
    mission = {
        "cruiseSpeed": 15,
        "firmwareType": 3,
        "globalPlanAltitudeMode": 1,
        "hoverSpeed": 5,
        "items": items,
        "plannedHomePosition": [*HOME, 123.4],
        "vehicleType": 10,
        "version": 2,
    }
    fence = {
        "circles": [
            {
                "circle": {"center": [LAT0 + 0.002, LON0], "radius": 800},
                "inclusion": True,
                "version": 1,
            }
        ],
        "polygons": [{"inclusion": False, "polygon": [list(p) for p in RECTANGLE], "version": 1}],
    }
    return _plan(mission, fence, [[LAT0, LON0 + 0.001, 10.0]])


def qgc_copter_plan() -> str:
    """A PX4 multirotor plan (firmwareType 12, vehicleType 2): take-off, waypoints, land."""
    items = [_simple(22, [0, 0, 0, None, *HOME, 20.0], seq=1)]
    items += [_simple(16, [0, 0, 0, None, *p, 20.0], seq=2 + i) for i, p in enumerate(ROUTE)]
    items.append(_simple(21, [0, 0, 0, None, *ROUTE[-1], 0.0], seq=7))
    mission = {
        "cruiseSpeed": 15,
        "firmwareType": 12,
        "globalPlanAltitudeMode": 1,
        "hoverSpeed": 5,
        "items": items,
        "plannedHomePosition": [*HOME, 88.0],
        "vehicleType": 2,
        "version": 2,
    }
    return _plan(mission, {"circles": [], "polygons": []}, [])


def qgc_legacy_plan() -> str:
    """The older item layouts: four ``params`` plus ``coordinate``, and ``param1``..``param4``."""
    items: list[dict[str, Any]] = []
    for i, (lat, lon) in enumerate(ROUTE[:3]):
        items.append(
            {
                "autoContinue": True,
                "command": 16,
                "coordinate": [lat, lon, 30],
                "doJumpId": i + 1,
                "frame": 3,
                "params": [0, 0, 0, None],
                "type": "SimpleItem",
            }
        )
    lat, lon = ROUTE[3]
    items.append(
        {
            "autoContinue": True,
            "command": 16,
            "coordinate": [lat, lon, 30],
            "frame": 3,
            "id": 4,
            "param1": 5,
            "param2": 0,
            "param3": 0,
            "param4": 0,
            "type": "missionItem",
        }
    )
    mission = {
        "cruiseSpeed": 15,
        "firmwareType": 3,
        "hoverSpeed": 5,
        "items": items,
        "plannedHomePosition": {"coordinate": [*HOME, 0], "type": "missionItem"},
        "vehicleType": 10,
        "version": 2,
    }
    return _plan(mission, {"circles": [], "polygons": []}, [])


def wpl_with_spaces() -> str:
    """A WPL 110 mission with space-separated, space-aligned fields (ArduPilot test style)."""
    rows = [(0, 1, 0, 16, 0, 0, 0, 0, *HOME, 120.0, 1)]
    rows.append((1, 0, 3, 178, 1, 1.5, -1, 0, 0, 0, 0, 1))
    rows += [(2 + i, 0, 3, 16, 0, 0, 0, 0, lat, lon, 0, 1) for i, (lat, lon) in enumerate(ROUTE)]
    lines = ["QGC WPL 110"]
    for row in rows:
        lines.append(" ".join(f"{v:<12}" if isinstance(v, float) else f"{v:<3}" for v in row))
    return "\n".join(line.rstrip() for line in lines) + "\n"


def _feature(geometry: Any, properties: dict[str, Any] | None, fid: Any = None) -> dict[str, Any]:
    out: dict[str, Any] = {
        "type": "Feature",
        "geometry": mapping(geometry),
        "properties": properties,
    }
    if fid is not None:
        out["id"] = fid
    return out


def geojson_files() -> dict[str, dict[str, Any]]:
    """Foreign GeoJSON of every RFC 7946 kind, geometries from shapely."""
    line3d = LineString([(lon, lat, 100.0 + i) for i, (lat, lon) in enumerate(ROUTE)])
    square = Polygon(_lonlat(RECTANGLE))
    return {
        "feature-numeric-id.geojson": _feature(
            line3d, {"stroke": "#ff0000", "stroke-width": 3, "name": "ridge walk"}, fid=42
        ),
        "bare-linestring.geojson": dict(mapping(LineString(_lonlat(ROUTE)))),
        "geometry-collection.geojson": dict(
            mapping(GeometryCollection([LineString(_lonlat(ROUTE)), square, Point(FAR[1], FAR[0])]))
        ),
        "multi-collection.geojson": {
            "type": "FeatureCollection",
            "features": [
                _feature(
                    MultiLineString([_lonlat(ROUTE[:3]), _lonlat(ROUTE[2:])]),
                    {"highway": "track", "surface": "gravel"},
                    fid="tracks",
                ),
                _feature(
                    MultiPolygon([square, Polygon([(x + 0.01, y) for x, y in _lonlat(RECTANGLE)])]),
                    {"landuse": "reservoir", "source": {"survey": 2021, "by": ["a", "b"]}},
                    fid=7,
                ),
                _feature(MultiPoint([(NEAR[1], NEAR[0]), (FAR[1], FAR[0])]), {"amenity": "bench"}),
                _feature(Point(LON0, LAT0), None, fid="start"),
            ],
        },
    }


def write_all(folder: Path = HERE) -> list[Path]:
    """Write every corpus file into ``folder``; return their paths."""
    texts = {
        "gpxpy-far-waypoints.gpx": gpx_far_waypoints(),
        "simplekml-multigeometry.kml": kml_multigeometry(),
        "qgc-rover-default-speeds.plan": qgc_rover_plan(),
        "qgc-px4-copter.plan": qgc_copter_plan(),
        "qgc-legacy-layouts.plan": qgc_legacy_plan(),
        "ardupilot-spaces.waypoints": wpl_with_spaces(),
    }
    for name, doc in geojson_files().items():
        texts[name] = json.dumps(doc, indent=2) + "\n"
    paths = []
    for name, text in texts.items():
        path = folder / name
        path.write_text(text, encoding="utf-8")
        paths.append(path)
    return paths


if __name__ == "__main__":
    for written in write_all():
        print(written.name)
