"""Compare a run (simulated or real) with its plan: cross-track error, legs, stops, zig-zag.

Everything is measured in the mission's local frame (its origin), so a real robot's log whose
own origin is its first fix compares the same as a simulation. Definitions:

- **stretches**: the run is compared, stretch by stretch, with the route it was following then:
  the primary from the start, and after each ``route_switch`` event the backup it switched to,
  from the point of the switch to the waypoint it rejoined at and on (``route=`` compares the
  whole run with one route instead);
- **reached** (``reached_by``): one definition for the whole product, the robot's own. When the
  log has the executive's ``waypoint_reached`` events (every simulated run; a robot that logs
  them), a waypoint is reached when the executive said so, on its *estimate* of where it was:
  the count is the run summary's ``waypoints_reached``. A log without them (a robot's GPS log)
  falls back to the logged track: waypoint ``i`` is reached at the first sample, after
  waypoint ``i - 1``, within ``waypoint_radius_m`` of it. Both counts are given:
  ``waypoints_reached`` by ``reached_by``, and ``waypoints_reached_on_track`` by the track
  (the true position in a simulation, which a GPS bias can keep a few metres off);
- **cross-track error**: each state sample's distance to the route followed at that time
  (metres), as mean, 95th percentile and maximum over the samples;
- **legs**: numbered from 1, between waypoints numbered from 1 as on the map and in the table
  (``from`` is ``"origin"`` for the drive from home to waypoint 1 when the run starts there,
  ``"switch"`` for the drive from where a route switch happened); a leg's time is the time
  between its two arrivals (None when the run never got there). The leg a stretch ended on (a
  failed run's last, or the primary's at a route switch) is ``unfinished``: no time, and its
  cross-track error and zig-zag over the part driven, which the run's figures include too;
- **stops**: spans of at least ``stop_min_s`` during which the robot moved less than
  ``stop_radius_m`` from where the span started (GPS jitter while standing is not motion),
  each marked with the waypoint (numbered from 1) of the primary route it lies within the
  waypoint radius of (a planned pause or scan);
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
from weed_core.runlog.compare_legs import Measured, Stretch, Track, measure, stats
from weed_core.runlog.data import RunData

F64 = npt.NDArray[np.float64]
COURSE_STEP_M = 0.5  # course over ground over steps of at least this much [m]


class CompareError(ValueError):
    """The run cannot be compared with the plan (no route, no track); the message says why."""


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
                    "at_waypoint": int(np.argmax(near)) + 1 if near.any() else None,
                }
            )
            i = j + 1
        else:
            i += 1
    return stops


def _followed(
    run: RunData, mission: dict[str, Any], t: F64, route: str | int | None
) -> list[tuple[int, dict[str, Any], int, int, int]]:
    """Return (route index, route, first sample, stop sample, first waypoint) per stretch."""
    routes = mission.get("routes") or []
    if route is not None or not routes:
        index, r = _pick_route(mission, route)
        return [(index, r, 0, len(t), 0)]
    ids = {str(r.get("id")): i for i, r in enumerate(routes)}
    out = [(0, routes[0], 0, len(t), 0)]
    for e in run.events:
        data = e.get("data") or {}
        if e.get("kind") != "route_switch" or str(data.get("to")) not in ids:
            continue
        first = int(np.searchsorted(t, float(e.get("t_s", 0.0))))
        i = ids[str(data.get("to"))]
        rejoin = int(data.get("rejoin_index", 0) or 0)
        last = out[-1]
        out[-1] = (last[0], last[1], last[2], first, last[4])
        out.append(
            (i, routes[i], first, len(t), min(max(rejoin, 0), len(routes[i]["waypoints"]) - 1))
        )
    return [o for o in out if o[3] > o[2] and routes[o[0]].get("waypoints")]


def _executive(run: RunData) -> dict[str, dict[int, float]] | None:
    """Return the executive's ``waypoint_reached`` times per route id and index, or None."""
    out: dict[str, dict[int, float]] = {}
    seen = False
    for e in run.events:
        if e.get("kind") != "waypoint_reached":
            continue
        seen = True
        data = e.get("data") or {}
        per = out.setdefault(str(data.get("route")), {})
        per.setdefault(int(data.get("index", -1)), float(e.get("t_s", math.nan)))
    return out if seen else None


def compare_run(
    run: RunData,
    mission: dict[str, Any],
    *,
    route: str | int | None = None,
    stop_min_s: float = 2.0,
    stop_radius_m: float = 0.3,
) -> dict[str, Any]:
    """Compare the run's track with the routes it followed (or ``route``); see the module doc."""
    _pick_route(mission, route)  # a clear error for no route or an unknown one
    origin = mission.get("origin") or {}
    first_wp = ((mission.get("routes") or [{}])[0].get("waypoints") or [{"lat": 0, "lon": 0}])[0]
    mframe = LocalFrame(
        float(origin.get("lat", first_wp["lat"])), float(origin.get("lon", first_wp["lon"]))
    )
    ok = np.isfinite(run.x_m) & np.isfinite(run.y_m)
    if ok.sum() < 2:
        raise CompareError("the run has fewer than two positions")
    t = run.t_s[ok]
    lat, lon = LocalFrame(run.info.origin_lat, run.info.origin_lon).to_geodetic_array(
        run.x_m[ok], run.y_m[ok]
    )
    x, y = mframe.to_local_array(lat, lon)
    track = Track(t, x, y, _course(x, y))
    reach = float((mission.get("settings") or {}).get("waypoint_radius_m", 3.0))
    executive = _executive(run)
    stretches = _followed(run, mission, t, route)
    if not stretches:
        raise CompareError("the route has no waypoints")
    measured: list[Measured] = []
    stops: list[dict[str, Any]] = []
    for k, (index, r, a, b, start_wp) in enumerate(stretches):
        wps = r["waypoints"]
        wx, wy = mframe.to_local_array(
            np.array([float(w["lat"]) for w in wps]), np.array([float(w["lon"]) for w in wps])
        )
        lead, lead_xy = None, None
        if k > 0:  # from where the robot switched to this route
            lead, lead_xy = "switch", (float(x[a]), float(y[a]))
        elif math.hypot(x[0], y[0]) <= reach and math.hypot(wx[0], wy[0]) > reach:
            lead, lead_xy = "origin", (0.0, 0.0)  # the drive from the origin (home)
        s = Stretch(index, r, a, b, start_wp, lead, lead_xy)
        per_route = None if executive is None else executive.get(str(r.get("id")), {})
        done = sum(len(m.result["legs"]) for m in measured)
        measured.append(measure(track, s, wx, wy, reach, per_route, done))
        for stop in _stops(t[a:b], x[a:b], y[a:b], wx, wy, stop_radius_m, stop_min_s, reach):
            stops.append({**stop, "route": r.get("id", "")})
    xte = np.concatenate([m.xte for m in measured])
    dev_cat = np.concatenate([d for m in measured for d in m.deviations] or [np.zeros(0)])
    cross_total = sum(m.crossings for m in measured)
    dist_total = sum(m.driven_m for m in measured)
    results = [m.result for m in measured]
    return {
        "route": results[0]["route"],
        "reached_by": "track" if executive is None else "executive",
        "stretches": [{k: v for k, v in r.items() if k != "legs"} for r in results],
        "samples": len(t),
        "duration_s": round(float(t[-1] - t[0]), 3),
        "distance_m": round(float(np.sum(np.hypot(np.diff(x), np.diff(y)))), 3),
        "planned_m": round(sum(r["planned_m"] for r in results), 3),
        "waypoint_radius_m": reach,
        "waypoints_reached": sum(r["waypoints_reached"] for r in results),
        "waypoints_reached_on_track": sum(r["waypoints_reached_on_track"] for r in results),
        "waypoints": sum(r["waypoints"] for r in results),
        "cross_track_m": stats(xte),
        "legs": [leg for r in results for leg in r["legs"]],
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
    return {"run": a, "other": b, "divergence_m": stats(d), "departs": departs}
