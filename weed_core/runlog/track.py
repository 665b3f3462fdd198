"""A run's track as decimated GeoJSON for the web map (RFC 7946: lon/lat order).

An hour at 10 Hz is 36,000 poses; a map needs the shape, not every sample. The track is
simplified in the local frame (metres, so the tolerance means the same everywhere) with
Douglas-Peucker (shapely), then converted to WGS84 longitude/latitude.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt
from shapely.geometry import LineString

from weed_core.geo import LocalFrame
from weed_core.runlog.data import RunData

F64 = npt.NDArray[np.float64]


def simplify_xy(x_m: F64, y_m: F64, tolerance_m: float) -> tuple[F64, F64]:
    """Return the vertices of the polyline simplified to within ``tolerance_m`` (NaN dropped)."""
    ok = np.isfinite(x_m) & np.isfinite(y_m)
    x, y = np.asarray(x_m, dtype=np.float64)[ok], np.asarray(y_m, dtype=np.float64)[ok]
    if len(x) < 3 or tolerance_m <= 0:
        return x, y
    line = LineString(np.column_stack([x, y])).simplify(tolerance_m, preserve_topology=False)
    coords = np.asarray(line.coords, dtype=np.float64)
    if len(coords) < 2:  # a robot that never moved: keep its start and end
        return x[[0, -1]], y[[0, -1]]
    return coords[:, 0].copy(), coords[:, 1].copy()


def _line(frame: LocalFrame, x: F64, y: F64, props: dict[str, Any]) -> dict[str, Any] | None:
    if len(x) < 2:
        return None
    lat, lon = frame.to_geodetic_array(x, y)
    coords = [[round(float(a), 7), round(float(b), 7)] for a, b in zip(lon, lat, strict=True)]
    return {
        "type": "Feature",
        "properties": props,
        "geometry": {"type": "LineString", "coordinates": coords},
    }


def track_geojson(run: RunData, tolerance_m: float = 0.5) -> dict[str, Any]:
    """Return a FeatureCollection: the track, the estimate, and the events as points.

    Features: a LineString with ``role`` ``"track"`` (truth for a simulated run, GPS for a
    robot's log); a LineString with ``role`` ``"estimate"`` when the log has the robot's own
    estimate; a Point with ``role`` ``"event"`` per event (``kind``, ``message``, ``t_s``),
    placed on the track at its time. Each line keeps ``points`` (vertices after simplifying)
    and ``samples`` (before).
    """
    frame = LocalFrame(run.info.origin_lat, run.info.origin_lon)
    features: list[dict[str, Any]] = []
    x, y = simplify_xy(run.x_m, run.y_m, tolerance_m)
    track = _line(
        frame,
        x,
        y,
        {
            "role": "track",
            "source": run.info.source,
            "samples": len(run.t_s),
            "points": len(x),
            "tolerance_m": tolerance_m,
            "duration_s": run.duration_s,
        },
    )
    if track is not None:
        features.append(track)
    if np.isfinite(run.est_x_m).any():
        ex, ey = simplify_xy(run.est_x_m, run.est_y_m, tolerance_m)
        est = _line(frame, ex, ey, {"role": "estimate", "samples": len(run.t_s), "points": len(ex)})
        if est is not None:
            features.append(est)
    ok = np.isfinite(run.x_m) & np.isfinite(run.y_m)
    if ok.any() and run.events:
        t = np.array([e["t_s"] for e in run.events])
        ex = np.interp(t, run.t_s[ok], run.x_m[ok])
        ey = np.interp(t, run.t_s[ok], run.y_m[ok])
        lat, lon = frame.to_geodetic_array(ex, ey)
        for e, a, b in zip(run.events, lat, lon, strict=True):
            features.append(
                {
                    "type": "Feature",
                    "properties": {
                        "role": "event",
                        "kind": e["kind"],
                        "message": e["message"],
                        "t_s": e["t_s"],
                        "level": e["level"],
                    },
                    "geometry": {
                        "type": "Point",
                        "coordinates": [round(float(b), 7), round(float(a), 7)],
                    },
                }
            )
    return {"type": "FeatureCollection", "features": features}
