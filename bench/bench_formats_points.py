"""Measure placing many points from other tools' files: GPX waypoints and GeoJSON Points.

Each point is tested against the whole route (scan stop within 10 m, else point of interest),
so the cost grows with points x route vertices. Prints, for a gpxpy file with a long wandering
track and many ``<wpt>`` (half near the track, half far) and for the same as foreign GeoJSON,
the import time and the points placed per second. Usage:
``python bench/bench_formats_points.py [--track N] [--points M]``.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from typing import Any

import gpxpy.gpx
import numpy as np

from weed_core.mission.formats import import_mission

LAT0, LON0 = 51.18, -2.03


def _track(n: int, rng: np.random.Generator) -> list[tuple[float, float]]:
    """A random walk of n points about 10 m apart that turns enough to survive simplification."""
    heading = np.cumsum(rng.normal(0.0, 0.6, n))
    north = np.cumsum(10.0 * np.cos(heading)) / 111_000.0
    east = np.cumsum(10.0 * np.sin(heading)) / (111_000.0 * math.cos(math.radians(LAT0)))
    return [(LAT0 + float(a), LON0 + float(b)) for a, b in zip(north, east, strict=True)]


def _points(track: list[tuple[float, float]], m: int, rng: np.random.Generator) -> list[Any]:
    out = []
    for k in range(m):
        lat, lon = track[int(rng.integers(len(track)))]
        off = 2e-5 if k % 2 == 0 else 5e-3  # about 2 m (a stop) or 500 m (a point of interest)
        out.append((lat + off, lon))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--track", type=int, default=5000, help="track points")
    parser.add_argument("--points", type=int, default=2000, help="waypoints to place")
    args = parser.parse_args()
    rng = np.random.default_rng(7)
    track = _track(args.track, rng)
    points = _points(track, args.points, rng)

    doc = gpxpy.gpx.GPX()
    segment = gpxpy.gpx.GPXTrackSegment()
    segment.points.extend(gpxpy.gpx.GPXTrackPoint(a, b) for a, b in track)
    trk = gpxpy.gpx.GPXTrack(name="walk")
    trk.segments.append(segment)
    doc.tracks.append(trk)
    doc.waypoints.extend(gpxpy.gpx.GPXWaypoint(a, b) for a, b in points)
    gpx = doc.to_xml(version="1.1").encode()

    features = [
        {
            "type": "Feature",
            "properties": {},
            "geometry": {"type": "LineString", "coordinates": [[b, a] for a, b in track]},
        },
    ] + [
        {
            "type": "Feature",
            "properties": {"n": k},
            "geometry": {"type": "Point", "coordinates": [b, a]},
        }
        for k, (a, b) in enumerate(points)
    ]
    geojson = json.dumps({"type": "FeatureCollection", "features": features}).encode()

    for name, data in (("walk.gpx", gpx), ("walk.geojson", geojson)):
        t0 = time.perf_counter()
        result = import_mission(data, name)
        elapsed = time.perf_counter() - t0
        mission = result.mission
        vertices = len(mission.primary.waypoints)
        pois = len(mission.points_of_interest)
        print(
            f"{name:13s} {len(data) / 1e6:5.2f} MB  route {vertices} waypoints  "
            f"{args.points} points -> {args.points - pois} stops, {pois} points of interest  "
            f"{elapsed:6.2f} s  {args.points / elapsed:8.0f} points/s"
        )


if __name__ == "__main__":
    main()
