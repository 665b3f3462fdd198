"""From a chosen order of scan points to mission routes: legs, merged corners, backups.

The primary route is home, then each shortest leg's corners and the scan points, then the end;
home itself is not a waypoint (the robot starts there and the estimate counts the leg from it).
Consecutive waypoints closer than the spacing are merged where the straight leg past the
nearer corner stays in free space (a scan point and the end are never dropped).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from shapely.geometry import LineString

from weed_core.mission.model import Route, Scan, SpeedProfile, Waypoint
from weed_core.planner.backups import Backup, Stretch, around
from weed_core.planner.geometry import PlanGeometry
from weed_core.planner.visibility import VisibilityGraph, path_nodes

F64 = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Stop:
    """A point of the primary path, local m; ``scan`` is the candidate index it scans, or None."""

    x_m: float
    y_m: float
    scan: int | None = None
    end: bool = False

    @property
    def xy(self) -> tuple[float, float]:
        """The position as a pair."""
        return (self.x_m, self.y_m)


def primary_stops(
    graph: VisibilityGraph, pred: npt.NDArray[np.int32], route: tuple[int, ...], first: int
) -> list[Stop]:
    """Return the primary path's points, home first, for a route over terminals."""
    xy = graph.xy

    def at(node: int, scan: int | None = None) -> Stop:
        return Stop(float(xy[node, 0]), float(xy[node, 1]), scan)

    stops = [at(graph.n_corners + route[0])]
    for a, b in itertools.pairwise(route):
        nodes = path_nodes(graph, pred, a, b)
        for node in nodes[1:-1]:
            stops.append(at(node))
        stops.append(at(nodes[-1], b - first if b >= first else None))
    last = stops[-1]
    stops[-1] = Stop(last.x_m, last.y_m, last.scan, end=True)
    return stops


def merge_close_stops(stops: list[Stop], spacing_m: float, geom: PlanGeometry) -> list[Stop]:
    """Drop corners closer than the spacing to a neighbour where the leg past them is clear."""
    out = list(stops)
    changed = True
    while changed:
        changed = False
        for i in range(1, len(out) - 1):
            here = out[i]
            if here.scan is not None or here.end:
                continue
            prev, nxt = out[i - 1], out[i + 1]
            close = min(
                np.hypot(here.x_m - prev.x_m, here.y_m - prev.y_m),
                np.hypot(here.x_m - nxt.x_m, here.y_m - nxt.y_m),
            )
            if close < spacing_m and geom.leg_clear(prev.xy, nxt.xy):
                del out[i]
                changed = True
                break
    return out


def stretches(stops: list[Stop], min_length_m: float) -> list[Stretch]:
    """Cut the primary path into stretches between stops (home, scans, the end).

    A stretch runs on over the next stops until it is at least ``min_length_m`` long: scans
    packed a range apart leave pieces too short for a detour outside the corridor, and a
    backup that skips a few scans to get past a blockage is what the robot then needs.
    """
    marks = [i for i, s in enumerate(stops) if i == 0 or s.scan is not None or s.end]
    xy = np.array([s.xy for s in stops])
    along = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    out = []
    a = marks[0]
    for b in marks[1:]:
        if along[b] - along[a] >= min_length_m or b == marks[-1]:
            out.append(Stretch(a, b, xy[a : b + 1]))
            a = b
    return out


def _waypoint(geom: PlanGeometry, x: float, y: float, name: str, scan: Scan | None) -> Waypoint:
    lat, lon = geom.frame.to_geodetic(x, y)
    return Waypoint(lat=lat, lon=lon, name=name, scan=scan)


def stop_waypoints(
    geom: PlanGeometry, stops: list[Stop], scan: Scan, end_name: str
) -> list[Waypoint]:
    """Return the waypoints of path points (home, index 0, left out by the caller)."""
    out = []
    count = 0
    for s in stops:
        if s.scan is not None:
            count += 1
            out.append(_waypoint(geom, s.x_m, s.y_m, f"scan {count}", scan))
        elif s.end:
            out.append(_waypoint(geom, s.x_m, s.y_m, end_name, None))
        else:
            out.append(_waypoint(geom, s.x_m, s.y_m, "", None))
    return out


def primary_route(
    geom: PlanGeometry, stops: list[Stop], scan: Scan, speed: SpeedProfile, end_name: str
) -> Route:
    """Build the primary route from the path points (home left out)."""
    waypoints = stop_waypoints(geom, stops[1:], scan, end_name)
    return Route(
        id="primary", name="generated plan", speed=speed, waypoints=tuple(waypoints), properties={}
    )


def backup_route(
    geom: PlanGeometry,
    index: int,
    backup: Backup,
    stops: list[Stop],
    primary: Route,
    speed: SpeedProfile,
    spacing_m: float,
) -> Route:
    """Build backup ``index``: its detour, then the primary from where the detour rejoins,
    routed round the blocked corridor wherever a later leg would cross it again."""
    start, end = backup.stretch.start, backup.stretch.end
    # The first point is where it leaves the primary, already scanned: no second scan there.
    x0, y0 = float(backup.xy[0, 0]), float(backup.xy[0, 1])
    leave = f"leave the primary at waypoint {start}" if start else "leave the primary at home"
    head = [_waypoint(geom, x0, y0, leave, None)]
    for x, y in backup.xy[1:-1]:
        head.append(_waypoint(geom, float(x), float(y), "", None))
    rest: list[Waypoint] = []
    for wp in primary.waypoints[end - 1 :]:  # stops[k] is primary waypoint k - 1
        if rest:
            a = np.array(geom.frame.to_local(rest[-1].lat, rest[-1].lon))
            b = np.array(geom.frame.to_local(wp.lat, wp.lon))
            if LineString([a, b]).intersects(backup.block):
                path = around(geom, backup.block, a, b, spacing_m, None)
                for x, y in path[1:-1] if path is not None else []:
                    rest.append(_waypoint(geom, float(x), float(y), "", None))
        rest.append(wp)
    name = f"backup {index}: around the {backup.reason} to waypoint {end}"
    return Route(
        id=f"backup-{index}", name=name, speed=speed, waypoints=(*head, *rest), properties={}
    )
