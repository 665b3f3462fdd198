"""Refuse an imported mission with a leg far outside any area the robot drives.

A ground robot's mission spans a few kilometres (the finale is 2 x 2 km; at 2 m/s a one-hour
budget covers 7.2 km). A leg of hundreds or thousands of kilometres comes from a broken
position (a MAVLink item at 0, 0 read literally, swapped latitude and longitude, a stray pin)
and used to show up only as an over-budget warning. The legs checked are the ones the robot
drives: home to the primary route's first waypoint, and each route's consecutive waypoints;
routes far from each other (a GPS device's tracks from two trips) are left to the planner's
warnings, since a backup starts from wherever the robot is. Anything past :data:`MAX_LEG_M`
is refused, naming the waypoint at the leg's end and how long the leg is.
"""

from __future__ import annotations

from typing import Final

import numpy as np
from pyproj import Geod

from weed_core.mission.errors import MissionError, Problem
from weed_core.mission.model import Mission

MAX_LEG_M: Final = 50_000.0  # [m] one leg; seven one-hour budgets at full speed
_GEOD: Final = Geod(ellps="WGS84")


def _km(d: float) -> str:
    return f"{d / 1000:,.0f} km" if d >= 10_000 else f"{d / 1000:.1f} km"


def _legs(mission: Mission) -> list[tuple[str, str, np.ndarray, np.ndarray]]:
    """Return each route's legs as (route label, route id, start/end lat-lon arrays (N, 4))."""
    out = []
    for r, route in enumerate(mission.routes):
        pts = np.array([(w.lat, w.lon) for w in route.waypoints], dtype=np.float64)
        if r == 0:  # the primary starts at home
            home = np.array([[mission.origin.lat, mission.origin.lon]])
            pts = np.vstack([home, pts])
        out.append((f"routes[{r}]", route.id, pts[:-1], pts[1:]))
    return out


def check_extent(mission: Mission, file: str, limit_m: float = MAX_LEG_M) -> None:
    """Raise MissionError naming each leg longer than ``limit_m`` (at most ten of them)."""
    problems: list[Problem] = []
    more = 0
    for label, route_id, a, b in _legs(mission):
        if not len(a):
            continue
        _, _, dist = _GEOD.inv(a[:, 1], a[:, 0], b[:, 1], b[:, 0])
        primary = label == "routes[0]"
        for i in np.flatnonzero(np.asarray(dist) > limit_m):
            if len(problems) == 10:
                more += 1
                continue
            k = int(i) - 1 if primary else int(i)  # leg i ends at waypoint k + 1
            here = "home" if primary and i == 0 else f"waypoints[{k}]"
            problems.append(
                Problem(
                    file,
                    f"{label} {route_id!r} waypoints[{k + 1}]",
                    "lat, lon",
                    f"the leg from {here} ({a[i, 0]:.6f}, {a[i, 1]:.6f}) to ({b[i, 0]:.6f}, "
                    f"{b[i, 1]:.6f}) is {_km(float(dist[i]))} long; that is far outside any "
                    f"area the robot drives (the limit is {_km(limit_m)} a leg): a missing or "
                    "wrong position?",
                )
            )
    if more:
        problems.append(Problem(file, "mission", "", f"{more} more such legs"))
    if problems:
        raise MissionError(problems)
