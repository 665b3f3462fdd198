"""One stretch of a run against the route it followed then: arrivals, legs, cross-track error.

The definitions are in :mod:`weed_core.runlog.compare`; this module measures one stretch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
import shapely
from shapely.geometry import LineString

F64 = npt.NDArray[np.float64]
CROSS_BAND_M = 0.02  # a crossing of the leg's line counts from this far on either side [m]


def stats(values: F64) -> dict[str, float | None]:
    """Return mean, 95th percentile and maximum (None each without values), rounded to mm."""
    if not len(values):
        return {"mean": None, "p95": None, "max": None}
    return {
        "mean": round(float(np.mean(values)), 3),
        "p95": round(float(np.percentile(values, 95)), 3),
        "max": round(float(np.max(values)), 3),
    }


@dataclass(frozen=True)
class Track:
    """The run's samples in the mission's local frame: times (s), positions (m), course (rad)."""

    t: F64
    x: F64
    y: F64
    course: F64


@dataclass(frozen=True)
class Stretch:
    """Samples ``first`` to ``stop - 1`` of a run, following ``route`` from ``start_wp`` on.

    ``lead`` names the point the stretch starts from before its first waypoint (``"origin"``:
    home; ``"switch"``: where the robot switched to this route) and ``lead_xy`` where it is;
    None when the stretch starts on its first waypoint.
    """

    route_index: int
    route: dict[str, Any]
    first: int
    stop: int
    start_wp: int
    lead: str | None = None
    lead_xy: tuple[float, float] | None = None


@dataclass
class Measured:
    """A stretch's figures (``result``, JSON-ready) and what the run's totals add up."""

    result: dict[str, Any]
    xte: F64
    deviations: list[F64]
    crossings: int
    driven_m: float


def _track_arrivals(x: F64, y: F64, pts: F64, lead: bool, reach: float) -> list[int | None]:
    """Return each point's first sample within ``reach``, in order (the lead at sample 0)."""
    arrive: list[int | None] = [0] if lead else []
    k = 0
    for wxi, wyi in pts[1 if lead else 0 :].tolist():
        hit = np.flatnonzero(np.hypot(x[k:] - wxi, y[k:] - wyi) <= reach)
        # sequential, so a lawnmower's neighbouring rows do not count for each other
        if not len(hit) or (arrive and arrive[-1] is None):
            arrive.append(None)
            continue
        k += int(hit[0])
        arrive.append(k)
    return arrive


def _executive_arrivals(
    t: F64, s: Stretch, count: int, reached: dict[int, float]
) -> list[int | None]:
    """Return each point's sample at the executive's ``waypoint_reached`` (the lead at 0)."""
    arrive: list[int | None] = [0] if s.lead is not None else []
    for k in range(s.start_wp, s.start_wp + count):
        when = reached.get(k)
        # Only this route's events count (routes are never taken up again), so an arrival
        # logged at t = 0, before the first state sample, is still this stretch's.
        if when is None or not len(t) or when > t[-1] + 1e-6:
            arrive.append(None)
            continue
        arrive.append(min(int(np.searchsorted(t, when - 1e-6)), len(t) - 1))
    return arrive


def measure(
    track: Track,
    s: Stretch,
    wx: F64,
    wy: F64,
    reach: float,
    reached: dict[int, float] | None,
    number0: int,
) -> Measured:
    """Measure one stretch; ``reached``: the executive's arrival times per waypoint, or None."""
    sl = slice(s.first, s.stop)
    t, x, y, course = track.t[sl], track.x[sl], track.y[sl], track.course[sl]
    ahead = list(range(s.start_wp, len(wx)))
    pts = np.array(
        ([list(s.lead_xy)] if s.lead_xy is not None else []) + [[wx[k], wy[k]] for k in ahead],
        dtype=np.float64,
    ).reshape(-1, 2)
    labels: list[str | int] = ([s.lead] if s.lead is not None else []) + [k + 1 for k in ahead]
    line = LineString(pts) if len(pts) > 1 else None
    if line is not None:
        xte = np.asarray(shapely.distance(shapely.points(x, y), line), dtype=np.float64)
    else:
        xte = np.hypot(x - pts[0, 0], y - pts[0, 1])
    on_track = _track_arrivals(x, y, pts, s.lead is not None, reach)
    arrive = on_track if reached is None else _executive_arrivals(t, s, len(ahead), reached)
    legs, deviations, cross_total, driven_total = [], [], 0, 0.0
    for i in range(len(pts) - 1):
        a, b = pts[i], pts[i + 1]
        length = float(math.hypot(*(b - a)))
        leg: dict[str, Any] = {
            "number": number0 + i + 1,
            "route": s.route.get("id", ""),
            "from": labels[i],
            "to": labels[i + 1],
            "length_m": round(length, 3),
            "time_s": None,
            "cross_track_m": stats(np.zeros(0)),
            "zigzag_deg": None,
            "crossings": None,
            "unfinished": False,  # True: the stretch ended on this leg (its figures so far)
        }
        i0, i1 = arrive[i], arrive[i + 1]
        finished = i0 is not None and i1 is not None and i1 > i0
        # the leg the robot was on when the stretch ended (a failed run's last): measured over
        # what it drove of it, with no time; no later waypoint was reached
        on_it = i0 is not None and i0 < len(t) - 1 and all(k is None for k in arrive[i + 1 :])
        if finished or on_it:
            assert i0 is not None
            end = i1 if finished and i1 is not None else len(t) - 1
            seg = slice(i0, end + 1)
            sx, sy = x[seg], y[seg]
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
            bearing = math.atan2(b[1] - a[1], b[0] - a[0])
            dev = np.remainder(course[seg][mid] - bearing + math.pi, 2 * math.pi) - math.pi
            dev = dev[np.isfinite(dev)]
            leg.update(
                time_s=round(float(t[end] - t[i0]), 3) if finished else None,
                # to the whole route, as the run's figure: within the arrival radius of a
                # corner the robot is already on the next leg, and that is no error
                cross_track_m=stats(xte[seg]),
                zigzag_deg=round(math.degrees(float(np.sqrt(np.mean(dev**2)))), 3)
                if len(dev)
                else None,
                crossings=crossings,
                unfinished=not finished,
            )
            cross_total += crossings
            driven_total += float(np.sum(np.hypot(np.diff(sx), np.diff(sy))))
            deviations.append(dev)
        legs.append(leg)
    lead = 1 if s.lead is not None else 0
    result = {
        "route": {
            "index": s.route_index,
            "id": s.route.get("id", ""),
            "name": s.route.get("name", ""),
        },
        "t0_s": round(float(t[0]), 3) if len(t) else None,
        "t1_s": round(float(t[-1]), 3) if len(t) else None,
        "from": s.lead if s.lead is not None else s.start_wp + 1,
        "first_waypoint": s.start_wp + 1,
        "waypoints": len(ahead),
        "waypoints_reached": sum(a is not None for a in arrive[lead:]),
        "waypoints_reached_on_track": sum(a is not None for a in on_track[lead:]),
        "planned_m": round(float(line.length) if line is not None else 0.0, 3),
        "cross_track_m": stats(xte),
        "legs": legs,
    }
    return Measured(result, xte, deviations, cross_total, driven_total)
