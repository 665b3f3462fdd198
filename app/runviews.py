"""Views of a run for the browser: the map overlay (GeoJSON), plot series and the time track.

All take a :class:`~weed_core.runlog.RunData` and return JSON-ready dicts. Arrays are decimated
so a one-hour run at 50 Hz still answers in a few kilobytes; NaN (a signal the log does not
have) becomes ``null``.
"""

from __future__ import annotations

import math
from typing import Any, Final

import numpy as np
import numpy.typing as npt
from shapely.geometry import LineString

from app.jsonsafe import json_safe
from weed_core.geo import LocalFrame
from weed_core.runlog import RunData

F64 = npt.NDArray[np.float64]

# Events that go on the map, with the marker category the UI styles (paper Figure 17).
MAP_EVENTS: Final[dict[str, str]] = {
    "mission_start": "start",
    "route_switch": "route_switch",
    "avoidance_start": "avoidance",
    "scan_start": "scan",
    "target_identified": "target",
    "derate": "derating",
    "progress_timeout": "failure",
    "shutdown": "failure",
    "disabled": "failure",
    "geofence_breach": "failure",
    "budget_exceeded": "failure",
    "mission_end": "end",
}

DEFAULT_TOLERANCE_M: Final = 0.5  # track simplification; well under the GPS error


def decimate_indices(n: int, max_points: int) -> npt.NDArray[np.int64]:
    """Indices of at most ``max_points`` samples spread evenly over ``n``, first and last kept."""
    if n <= max_points:
        return np.arange(n, dtype=np.int64)
    if max_points < 2:
        return np.array([0], dtype=np.int64)[:max_points]
    return np.unique(np.linspace(0, n - 1, max_points).round().astype(np.int64))


def json_floats(values: F64, digits: int = 6) -> list[float | None]:
    """Round and turn NaN/inf into None so the list is valid JSON."""
    rounded = np.round(np.asarray(values, dtype=np.float64), digits)
    finite = np.isfinite(rounded)
    if finite.all():
        out: list[float | None] = rounded.tolist()
        return out
    return [float(v) if ok else None for v, ok in zip(rounded.tolist(), finite, strict=True)]


def _frame(run: RunData) -> LocalFrame:
    return LocalFrame(run.info.origin_lat, run.info.origin_lon)


def _finite_xy(x: F64, y: F64) -> npt.NDArray[np.bool_]:
    return np.isfinite(x) & np.isfinite(y)


def _line_feature(
    frame: LocalFrame, x: F64, y: F64, tolerance_m: float, props: dict[str, Any]
) -> dict[str, Any] | None:
    ok = _finite_xy(x, y)
    if ok.sum() < 2:
        return None
    simple = LineString(np.column_stack([x[ok], y[ok]])).simplify(
        tolerance_m, preserve_topology=False
    )
    xy = np.asarray(simple.coords, dtype=np.float64)
    lat, lon = frame.to_geodetic_array(xy[:, 0], xy[:, 1])
    coords = np.column_stack([np.round(lon, 8), np.round(lat, 8)]).tolist()
    return {
        "type": "Feature",
        "geometry": {"type": "LineString", "coordinates": coords},
        "properties": {
            **props,
            "points": len(coords),
            "points_original": int(ok.sum()),
            "tolerance_m": tolerance_m,
        },
    }


def _route_features(mission: dict[str, Any] | None) -> list[dict[str, Any]]:
    if not mission:
        return []
    features = []
    for priority, route in enumerate(mission.get("routes", [])):
        coords = [[w["lon"], w["lat"]] for w in route.get("waypoints", [])]
        if len(coords) < 2:
            continue
        features.append(
            {
                "type": "Feature",
                "geometry": {"type": "LineString", "coordinates": coords},
                "properties": {
                    "role": "route",
                    "id": route.get("id", ""),
                    "name": route.get("name", ""),
                    "priority": priority,
                },
            }
        )
    return features


def _world_features(mission: dict[str, Any] | None) -> list[dict[str, Any]]:
    """The world the run was simulated in (obstacles and hazards only the simulator saw).

    A campaign run's world has random obstacles and moved known ones that the mission under
    edit does not hold; without them the map could not show why such a run failed.
    """
    if not mission:
        return []
    world = mission.get("world") or {}
    features = []
    groups = (("world_obstacle", world.get("obstacles")), ("world_hazard", world.get("hazards")))
    for role, items in groups:
        for item in items or []:
            ring = [[p["lon"], p["lat"]] for p in item.get("points", [])]
            if len(ring) < 2:
                continue
            line = item.get("shape") == "line" or len(ring) < 3
            geometry = (
                {"type": "LineString", "coordinates": ring}
                if line
                else {"type": "Polygon", "coordinates": [[*ring, ring[0]]]}
            )
            props = {"role": role, "id": item.get("id", ""), "name": item.get("name", "")}
            props["kind"] = item.get("kind", "")
            features.append({"type": "Feature", "geometry": geometry, "properties": props})
    return features


def _targets(mission: dict[str, Any] | None) -> dict[str, tuple[float, float]]:
    if not mission:
        return {}
    return {
        t["id"]: (float(t["lat"]), float(t["lon"]))
        for t in mission.get("world", {}).get("targets", [])
        if "id" in t
    }


def _position_at(run: RunData, t_s: float) -> tuple[float, float] | None:
    ok = _finite_xy(run.x_m, run.y_m)
    if not ok.any():
        return None
    t, x, y = run.t_s[ok], run.x_m[ok], run.y_m[ok]
    return float(np.interp(t_s, t, x)), float(np.interp(t_s, t, y))


def _event_xy(data: Any) -> tuple[float, float] | None:
    """The robot position an event carries (``x_m``, ``y_m``), if it carries a finite one."""
    if not isinstance(data, dict):
        return None
    x, y = data.get("x_m"), data.get("y_m")
    if not (isinstance(x, int | float) and isinstance(y, int | float)):
        return None
    return (float(x), float(y)) if math.isfinite(x) and math.isfinite(y) else None


def _event_features(run: RunData, frame: LocalFrame) -> list[dict[str, Any]]:
    targets = _targets(run.info.mission)
    features = []
    for e in run.events:
        category = MAP_EVENTS.get(str(e.get("kind", "")))
        if category is None:
            continue
        t_s = float(e.get("t_s", 0.0))
        data = e.get("data") or {}
        props: dict[str, Any] = {
            "role": "event",
            "kind": e.get("kind"),
            "category": category,
            "message": e.get("message", ""),
            "t_s": round(t_s, 3),
            "level": e.get("level"),
            "data": json_safe(data),
        }
        robot_xy = _event_xy(data) or _position_at(run, t_s)
        if robot_xy is None:
            continue
        robot_lat, robot_lon = frame.to_geodetic(*robot_xy)
        lat_lon = (robot_lat, robot_lon)
        target_id = data.get("target_id", data.get("id")) if isinstance(data, dict) else None
        if category == "target" and target_id in targets:
            # The marker goes on the target; the robot's position says where it was seen from.
            lat_lon = targets[target_id]
            props["target_id"] = target_id
            props["robot_lat"], props["robot_lon"] = round(robot_lat, 8), round(robot_lon, 8)
        lat, lon = lat_lon
        if not (math.isfinite(lat) and math.isfinite(lon)):
            continue
        features.append(
            {
                "type": "Feature",
                "geometry": {"type": "Point", "coordinates": [round(lon, 8), round(lat, 8)]},
                "properties": props,
            }
        )
    return features


def trajectory_geojson(
    run: RunData, mission: dict[str, Any] | None = None, tolerance_m: float = DEFAULT_TOLERANCE_M
) -> dict[str, Any]:
    """The run on the map: simplified track (and estimate), planned routes, its world, events.

    ``mission`` (native JSON) gives the planned routes when the log does not carry its mission.
    """
    frame = _frame(run)
    planned = run.info.mission or mission
    features: list[dict[str, Any]] = []
    track = _line_feature(frame, run.x_m, run.y_m, tolerance_m, {"role": "track"})
    if track is not None:
        features.append(track)
    estimate = _line_feature(
        frame, run.est_x_m, run.est_y_m, tolerance_m, {"role": "track_estimate"}
    )
    if estimate is not None:
        features.append(estimate)
    features.extend(_route_features(planned))
    features.extend(_world_features(planned))
    features.extend(_event_features(run, frame))
    return {
        "type": "FeatureCollection",
        "features": features,
        "properties": {
            "origin": {"lat": run.info.origin_lat, "lon": run.info.origin_lon},
            "duration_s": run.duration_s,
            "source": run.info.source,
        },
    }


def series(run: RunData, max_points: int) -> dict[str, Any]:
    """Signals over time for the plots, decimated to ``max_points`` samples."""
    idx = decimate_indices(len(run.t_s), max_points)
    return {
        "t_s": json_floats(run.t_s[idx], 3),
        "speed_mps": json_floats(run.speed_mps[idx], 4),
        "module_angles_rad": [json_floats(run.module_angles_rad[idx, i], 5) for i in range(3)],
        "driver_temps_c": [json_floats(run.driver_temps_c[idx, i], 3) for i in range(6)],
        "derate_factor": json_floats(run.derate_factor[idx], 4),
        "speed_scale_k": json_floats(run.speed_scale_k[idx], 4),
        "points": len(idx),
        "points_original": len(run.t_s),
    }


def track(run: RunData, max_points: int) -> dict[str, Any]:
    """The pose over time in latitude/longitude, for the time slider."""
    idx = decimate_indices(len(run.t_s), max_points)
    x, y = run.x_m[idx], run.y_m[idx]
    lat, lon = _frame(run).to_geodetic_array(x, y)
    bad = ~_finite_xy(x, y)
    lat[bad] = np.nan
    lon[bad] = np.nan
    return {
        "t_s": json_floats(run.t_s[idx], 3),
        "lat": json_floats(lat, 8),
        "lon": json_floats(lon, 8),
        "yaw_rad": json_floats(run.yaw_rad[idx], 5),
        "points": len(idx),
        "points_original": len(run.t_s),
    }
