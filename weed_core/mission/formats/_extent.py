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


def check_extent(mission: Mission, file: str, limit_m: float = MAX_LEG_M) -> None:
    """Raise MissionError naming each leg longer than ``limit_m`` (at most ten of them)."""
    problems: list[Problem] = []
    starts: list[tuple[str, float, float]] = []
    ends: list[tuple[str, float, float]] = []
    first = mission.primary.waypoints[0]
    starts.append(("home", mission.origin.lat, mission.origin.lon))
    ends.append((f"routes[0] {mission.primary.id!r} waypoints[0]", first.lat, first.lon))
    for r, route in enumerate(mission.routes):
        for k in range(1, len(route.waypoints)):
            a, b = route.waypoints[k - 1], route.waypoints[k]
            starts.append((f"waypoints[{k - 1}]", a.lat, a.lon))
            ends.append((f"routes[{r}] {route.id!r} waypoints[{k}]", b.lat, b.lon))
    lat1 = np.array([s[1] for s in starts])
    lon1 = np.array([s[2] for s in starts])
    lat2 = np.array([e[1] for e in ends])
    lon2 = np.array([e[2] for e in ends])
    _, _, dist = _GEOD.inv(lon1, lat1, lon2, lat2)
    far = np.flatnonzero(np.asarray(dist) > limit_m)
    for i in far[:10]:
        (here, la, lo), (there, lb, lb_lon) = starts[i], ends[i]
        problems.append(
            Problem(
                file,
                there,
                "lat, lon",
                f"the leg from {here} ({la:.6f}, {lo:.6f}) to ({lb:.6f}, {lb_lon:.6f}) is "
                f"{_km(float(dist[i]))} long; that is far outside any area the robot drives "
                f"(the limit is {_km(limit_m)} a leg): a missing or wrong position?",
            )
        )
    if far.size > 10:
        problems.append(Problem(file, "mission", "", f"{far.size - 10} more such legs"))
    if problems:
        raise MissionError(problems)
