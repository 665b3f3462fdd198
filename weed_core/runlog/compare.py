"""Compare a run (simulated or real) with its plan: cross-track error, legs, stops, zig-zag.

Everything is measured in the mission's local frame (its origin), so a real robot's log whose
own origin is its first fix compares the same as a simulation. Definitions:

- **cross-track error**: each state sample's distance to the planned route's polyline (metres),
  reported as mean, 95th percentile and maximum over the samples;
- **legs**: waypoint ``i`` counts as reached at the first sample, after waypoint ``i - 1`` was
  reached, within the mission's ``waypoint_radius_m`` of it; a leg's time is the time between
  its two waypoints' arrivals (None when the run never got there); a run that starts at the
  mission origin (within that radius) first drives the leg from the origin to waypoint 0;
- **stops**: spans of at least ``stop_min_s`` during which the robot moved less than
  ``stop_radius_m`` from where the span started (GPS jitter while standing is not motion),
  each marked when it lies within the waypoint radius of a waypoint (a planned pause or scan);
- **zig-zag index** (the paper's QE1 lesson: the robot weaved along straight roads): on the
  straight part of each leg (outside the arrival radius of both ends), the RMS in degrees of
  the course over ground (direction of travel over steps of at least 0.5 m) against the leg's
  bearing, and how often the track crosses the leg's line per 100 m driven. A robot that
  tracks the line well scores a few degrees and few crossings.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt
import shapely
from shapely.geometry import LineString

from weed_core.geo import LocalFrame
from weed_core.runlog.data import RunData

F64 = npt.NDArray[np.float64]
COURSE_STEP_M = 0.5  # course over ground over steps of at least this much [m]
CROSS_BAND_M = 0.02  # a crossing of the leg's line counts from this far on either side [m]


class CompareError(ValueError):
    """The run cannot be compared with the plan (no route, no track); the message says why."""


def _stats(values: F64) -> dict[str, float | None]:
    if not len(values):
        return {"mean": None, "p95": None, "max": None}
    return {
        "mean": round(float(np.mean(values)), 3),
        "p95": round(float(np.percentile(values, 95)), 3),
        "max": round(float(np.max(values)), 3),
    }


def _pick_route(mission: dict[str, Any], route: str | int | None) -> tuple[int, dict[str, Any]]:
    routes = mission.get("routes") or []
    if not routes:
        raise CompareError("the mission has no route to compare with")
    if route is None:
        return 0, routes[0]
    for i, r in enumerate(routes):
        if r.get("id") == route or str(i) == str(route):
            return i, r
    ids = ", ".join(str(r.get("id", i)) for i, r in enumerate(routes))
    raise CompareError(f"the mission has no route {route!r} (routes: {ids})")


def _course(x: F64, y: F64) -> F64:
    """Return the direction of travel at each sample (NaN until it has moved COURSE_STEP_M)."""
    out = np.full(len(x), np.nan)
    anchor = 0
    # The loop reads Python floats: indexing numpy arrays one element at a time made the two
    # loops of a comparison 80 of its 140 ms (a finale, under load); the values are the same.
    xs, ys = x.tolist(), y.tolist()
    for i in range(1, len(xs)):
        dx, dy = xs[i] - xs[anchor], ys[i] - ys[anchor]
        if dx * dx + dy * dy >= COURSE_STEP_M**2:
            out[anchor + 1 : i + 1] = math.atan2(dy, dx)
            anchor = i
    return out


def _stops(
    t: F64, x: F64, y: F64, wx: F64, wy: F64, radius: float, min_s: float, reach_m: float
) -> list[dict[str, Any]]:
    stops: list[dict[str, Any]] = []
    i, n = 0, len(t)
    ts, xs, ys = t.tolist(), x.tolist(), y.tolist()  # Python floats: see _course
    while i < n:
        j = i
        while j + 1 < n and math.hypot(xs[j + 1] - xs[i], ys[j + 1] - ys[i]) < radius:
            j += 1
        if ts[j] - ts[i] >= min_s:
            near = np.hypot(wx - x[i], wy - y[i]) <= reach_m if len(wx) else np.zeros(0, bool)
            stops.append(
                {
                    "t_s": round(float(t[i]), 3),
                    "duration_s": round(float(t[j] - t[i]), 3),
                    "x_m": round(float(x[i]), 3),
                    "y_m": round(float(y[i]), 3),
                    "at_waypoint": int(np.argmax(near)) if near.any() else None,
                }
            )
            i = j + 1
        else:
            i += 1
    return stops


def compare_run(
    run: RunData,
    mission: dict[str, Any],
    *,
    route: str | int | None = None,
    stop_min_s: float = 2.0,
    stop_radius_m: float = 0.3,
) -> dict[str, Any]:
    """Compare the run's track with a route of ``mission`` (native JSON); see the module doc."""
    index, r = _pick_route(mission, route)
    wps = r.get("waypoints") or []
    if len(wps) < 1:
        raise CompareError(f"route {r.get('id', index)!r} has no waypoints")
    origin = mission.get("origin") or {}
    mframe = LocalFrame(
        float(origin.get("lat", wps[0]["lat"])), float(origin.get("lon", wps[0]["lon"]))
    )
    ok = np.isfinite(run.x_m) & np.isfinite(run.y_m)
    if ok.sum() < 2:
        raise CompareError("the run has fewer than two positions")
    t = run.t_s[ok]
    lat, lon = LocalFrame(run.info.origin_lat, run.info.origin_lon).to_geodetic_array(
        run.x_m[ok], run.y_m[ok]
    )
    x, y = mframe.to_local_array(lat, lon)
    wx, wy = mframe.to_local_array(
        np.array([float(w["lat"]) for w in wps]), np.array([float(w["lon"]) for w in wps])
    )
    reach = float((mission.get("settings") or {}).get("waypoint_radius_m", 3.0))
    px, py = list(wx), list(wy)
    if math.hypot(x[0], y[0]) <= reach and math.hypot(wx[0], wy[0]) > reach:
        px, py = [0.0, *px], [0.0, *py]  # the drive from the origin (home) to waypoint 0
    pts = np.column_stack([px, py])
    line = LineString(pts) if len(pts) > 1 else None
    points = shapely.points(x, y)
    xte = (
        shapely.distance(points, line)
        if line is not None
        else np.hypot(x - pts[0, 0], y - pts[0, 1])
    )
    # arrivals: sequential, so a lawnmower's neighbouring rows do not count for each other
    arrive: list[int | None] = []
    k = 0
    for wxi, wyi in pts.tolist():
        d = np.hypot(x[k:] - wxi, y[k:] - wyi)
        hit = np.flatnonzero(d <= reach)
        if not len(hit) or (arrive and arrive[-1] is None):
            arrive.append(None)
            continue
        k += int(hit[0])
        arrive.append(k)
    course = _course(x, y)
    legs = []
    cross_total, dist_total = 0, 0.0
    dev_all: list[F64] = []
    for i in range(len(pts) - 1):
        a, b = pts[i], pts[i + 1]
        bearing = math.atan2(b[1] - a[1], b[0] - a[0])
        length = float(math.hypot(*(b - a)))
        i0, i1 = arrive[i], arrive[i + 1]
        leg: dict[str, Any] = {
            "index": i,
            "from": "origin" if len(pts) > len(wps) and i == 0 else i - (len(pts) - len(wps)),
            "to": i + 1 - (len(pts) - len(wps)),
            "length_m": round(length, 3),
            "time_s": None,
            "cross_track_m": _stats(np.zeros(0)),
            "zigzag_deg": None,
            "crossings": None,
        }
        if i0 is not None and i1 is not None and i1 > i0:
            seg = slice(i0, i1 + 1)
            sx, sy = x[seg], y[seg]
            # to the whole route, as the run's figure: within the arrival radius of a corner
            # the robot is already on the next leg, and its distance to this one is no error
            d = np.asarray(xte, dtype=np.float64)[seg]
            # the straight part only: not within the arrival radius of either end, where the
            # robot is still turning from the leg before or already towards the next
            mid = (np.hypot(sx - a[0], sy - a[1]) > reach) & (
                np.hypot(sx - b[0], sy - b[1]) > reach
            )
            lateral = ((b[0] - a[0]) * (sy - a[1]) - (b[1] - a[1]) * (sx - a[0])) / max(
                length, 1e-9
            )
            side = np.sign(lateral[mid & (np.abs(lateral) > CROSS_BAND_M)])
            crossings = int(np.count_nonzero(np.diff(side))) if len(side) > 1 else 0
            dev = np.remainder(course[seg][mid] - bearing + math.pi, 2 * math.pi) - math.pi
            dev = dev[np.isfinite(dev)]
            driven = float(np.sum(np.hypot(np.diff(sx), np.diff(sy))))
            leg.update(
                time_s=round(float(t[i1] - t[i0]), 3),
                cross_track_m=_stats(d),
                zigzag_deg=round(math.degrees(float(np.sqrt(np.mean(dev**2)))), 3)
                if len(dev)
                else None,
                crossings=crossings,
            )
            cross_total += crossings
            dist_total += driven
            dev_all.append(dev)
        legs.append(leg)
    dev_cat = np.concatenate(dev_all) if dev_all else np.zeros(0)
    stops = _stops(t, x, y, wx, wy, stop_radius_m, stop_min_s, reach)
    reached = sum(1 for a in arrive[len(pts) - len(wps) :] if a is not None)
    return {
        "route": {"index": index, "id": r.get("id", ""), "name": r.get("name", "")},
        "samples": len(t),
        "duration_s": round(float(t[-1] - t[0]), 3),
        "distance_m": round(float(np.sum(np.hypot(np.diff(x), np.diff(y)))), 3),
        "planned_m": round(float(line.length) if line is not None else 0.0, 3),
        "waypoint_radius_m": reach,
        "waypoints_reached": reached,
        "waypoints": len(wps),
        "cross_track_m": _stats(np.asarray(xte, dtype=np.float64)),
        "legs": legs,
        "stops": {
            "count": len(stops),
            "total_s": round(sum(s["duration_s"] for s in stops), 3),
            "items": stops,
        },
        "zigzag": {
            "index_deg": round(math.degrees(float(np.sqrt(np.mean(dev_cat**2)))), 3)
            if len(dev_cat)
            else None,
            "crossings_per_100m": round(100.0 * cross_total / dist_total, 3)
            if dist_total > 0
            else None,
        },
    }


def _mission_xy(run: RunData, frame: LocalFrame) -> tuple[F64, F64, F64]:
    ok = np.isfinite(run.x_m) & np.isfinite(run.y_m)
    lat, lon = LocalFrame(run.info.origin_lat, run.info.origin_lon).to_geodetic_array(
        run.x_m[ok], run.y_m[ok]
    )
    x, y = frame.to_local_array(lat, lon)
    return run.t_s[ok], x, y


def compare_runs(
    run: RunData, other: RunData, mission: dict[str, Any], *, route: str | int | None = None
) -> dict[str, Any]:
    """Compare two runs of one mission (a real one and its rehearsal) with the plan and each other.

    ``divergence_m``: each sample of ``run``'s distance to ``other``'s track (mean, p95, max);
    ``departs``: the first sample of ``run`` farther than twice the waypoint radius from
    ``other``'s track (where reality left the rehearsal), or None.
    """
    a = compare_run(run, mission, route=route)
    b = compare_run(other, mission, route=route)
    origin = mission.get("origin") or {}
    first = (mission.get("routes") or [{}])[0].get("waypoints") or [{"lat": 0.0, "lon": 0.0}]
    frame = LocalFrame(
        float(origin.get("lat", first[0]["lat"])), float(origin.get("lon", first[0]["lon"]))
    )
    ta, xa, ya = _mission_xy(run, frame)
    _, xb, yb = _mission_xy(other, frame)
    if len(xb) < 2 or len(xa) < 1:
        raise CompareError("both runs need at least two positions")
    d = shapely.distance(shapely.points(xa, ya), LineString(np.column_stack([xb, yb])))
    d = np.asarray(d, dtype=np.float64)
    far = np.flatnonzero(d > 2 * a["waypoint_radius_m"])
    departs = None
    if len(far):
        i = int(far[0])
        lat, lon = frame.to_geodetic(float(xa[i]), float(ya[i]))
        departs = {
            "t_s": round(float(ta[i]), 3),
            "x_m": round(float(xa[i]), 3),
            "y_m": round(float(ya[i]), 3),
            "lat": round(lat, 8),
            "lon": round(lon, 8),
            "distance_m": round(float(d[i]), 3),
        }
    return {"run": a, "other": b, "divergence_m": _stats(d), "departs": departs}
