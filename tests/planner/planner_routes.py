"""A planned mission's routes in local metres, and a backup cut into its parts, for the tests."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from shapely.geometry import LineString
from shapely.geometry.base import BaseGeometry

from weed_core.geo import LocalFrame
from weed_core.mission.model import Mission, Route
from weed_core.planner.result import BackupInfo


def local_xy(mission: Mission, route: Route) -> npt.NDArray[np.float64]:
    """Return a route's waypoints in the mission's local metres (home first for the primary)."""
    frame = LocalFrame(mission.origin.lat, mission.origin.lon)
    xy = [frame.to_local(w.lat, w.lon) for w in route.waypoints]
    if route is mission.primary:
        xy.insert(0, (0.0, 0.0))
    return np.array(xy)


def split_backup(
    mission: Mission, info: BackupInfo
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Return (replaced stretch, detour, rest) of a backup, in local m, from its waypoints."""
    primary = local_xy(mission, mission.primary)  # index k + 1 is primary waypoint k
    backup = local_xy(mission, next(r for r in mission.routes if r.id == info.id))
    rejoin = info.rejoins_at + 1
    # It leaves at a stop before the rejoin (the last one there: home is also the end).
    leave = int(np.flatnonzero(np.hypot(*(primary[:rejoin] - backup[0]).T) < 0.01)[-1])
    at = int(np.flatnonzero(np.hypot(*(backup - primary[rejoin]).T) < 0.01)[0])
    return primary[leave : rejoin + 1], backup[: at + 1], backup[at:]


def share(path: npt.NDArray[np.float64], area: BaseGeometry) -> float:
    """Return the share of a path's length inside an area."""
    line = LineString(path)
    return float(line.intersection(area).length / line.length)
