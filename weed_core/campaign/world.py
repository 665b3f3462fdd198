"""World randomization of a campaign run: random unknown obstacles and an error of the known map.

Unknown obstacles are drawn from three families a robot meets on open training ground, sized as
they are in the field (footprints as the sonar and the bumper meet them):

- trees: a trunk of 0.3-0.9 m diameter (a 10-60 year broadleaf), 6-15 m tall, blocks the camera;
- rocks or boulders: 0.5-1.5 m across, 0.3-1.0 m tall, an irregular ring, too low to block it;
- cars: 4.2-4.9 m by 1.7-1.9 m (a small to mid-size car), 1.5 m tall, at any heading.

They are placed inside the geofence (or, without one, the mission's bounding box grown by
``AREA_MARGIN_M``), wholly inside it, at least ``START_CLEAR_M`` from the start, and
``GAP_M`` clear of every obstacle, target and of one another. When an obstacle finds no place
in ``MAX_TRIES`` draws the area counts as full and placing stops (the placed count is reported).

The map error moves every known obstacle (``mission.obstacles``) by one offset of sigma
``obstacle_jitter_m`` per axis: the real obstacle becomes an unknown world obstacle at the moved
place, while the planner keeps believing the map (its old outline becomes a no-go area, which
only the planner sees).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import Point, Polygon, box
from shapely.geometry.base import BaseGeometry

from weed_core.geo import LocalFrame
from weed_core.mission.model import LatLon, Mission, NoGoArea, Obstacle
from weed_core.world.model import obstacle_polygon

START_CLEAR_M = 8.0  # no random obstacle within this of the start, m
GAP_M = 1.0  # clearance kept around every random obstacle, m
AREA_MARGIN_M = 20.0  # the bounding area's margin when the mission has no geofence, m
MAX_TRIES = 100  # placement draws per obstacle
KINDS = (("tree", 0.4), ("rock", 0.4), ("vehicle", 0.2))


@dataclass(frozen=True)
class WorldDraw:
    """What the randomization did to one run's world."""

    mission: Mission
    unknown_placed: int = 0
    jitter_m: float = 0.0


def _shape(kind: str, rng: np.random.Generator) -> tuple[Polygon, float]:
    """Return one obstacle's footprint around (0, 0), metres, and its height, m."""
    if kind == "tree":
        r = float(rng.uniform(0.15, 0.45))
        return Point(0, 0).buffer(r, quad_segs=3), float(rng.uniform(6.0, 15.0))
    if kind == "rock":
        n = 7
        ang = np.sort(rng.uniform(0, math.tau, n))
        rad = float(rng.uniform(0.25, 0.75)) * rng.uniform(0.7, 1.0, n)
        ring = [
            (float(r * math.cos(a)), float(r * math.sin(a))) for r, a in zip(rad, ang, strict=True)
        ]
        return Polygon(ring).convex_hull, float(rng.uniform(0.3, 1.0))  # type: ignore[return-value]
    length, width = float(rng.uniform(4.2, 4.9)), float(rng.uniform(1.7, 1.9))
    car = box(-length / 2, -width / 2, length / 2, width / 2)
    return affinity.rotate(car, float(rng.uniform(0, 360))), 1.5


def _area(mission: Mission, frame: LocalFrame) -> Polygon:
    """Return where random obstacles may go: the geofence, or the mission's grown bounding box."""
    if mission.geofence is not None:
        ring = [frame.to_local(p.lat, p.lon) for p in mission.geofence.points]
        return Polygon(ring).buffer(0)  # type: ignore[return-value]
    pts = [frame.to_local(w.lat, w.lon) for r in mission.routes for w in r.waypoints]
    pts += [(0.0, 0.0)]
    for ob in (*mission.obstacles, *mission.world.obstacles):
        pts += [frame.to_local(p.lat, p.lon) for p in ob.points]
    xs, ys = [p[0] for p in pts], [p[1] for p in pts]
    m = AREA_MARGIN_M
    return box(min(xs) - m, min(ys) - m, max(xs) + m, max(ys) + m)


def _ring(frame: LocalFrame, poly: BaseGeometry) -> tuple[LatLon, ...]:
    """Return a local polygon's outer ring as lat/lon points (the closing point left out)."""
    xy = np.asarray(poly.exterior.coords)[:-1]  # type: ignore[attr-defined]
    lat, lon = frame.to_geodetic_array(xy[:, 0], xy[:, 1])
    return tuple(LatLon(lat=a, lon=o) for a, o in zip(lat.tolist(), lon.tolist(), strict=True))


def footprints(frame: LocalFrame, obstacles: Sequence[Obstacle]) -> list[BaseGeometry]:
    """Return the obstacles' local footprints, as the world builds them, in a few array calls.

    ``weed_core.world.model.obstacle_polygon`` per obstacle costs about a millisecond (one
    projection call and one shapely constructor each); placing random obstacles in the finale
    needs all of its ~400 per run, so they are projected and built here in one go.
    """
    if not obstacles:
        return []
    counts = np.array([len(o.points) for o in obstacles])
    lat = np.array([p.lat for o in obstacles for p in o.points])
    lon = np.array([p.lon for o in obstacles for p in o.points])
    x, y = frame.to_local_array(lat, lon)
    coords = np.column_stack([x, y])
    owner = np.repeat(np.arange(len(obstacles)), counts)
    is_line = np.array([o.shape == "line" for o in obstacles])
    out: list[BaseGeometry] = [Point()] * len(obstacles)
    polys = np.flatnonzero(~is_line)
    if polys.size:
        keep = ~is_line[owner]
        rank = np.cumsum(~is_line) - 1  # indices must run 0..n-1 over the polygons alone
        rings = np.asarray(
            shapely.polygons(shapely.linearrings(coords[keep], indices=rank[owner[keep]]))
        )
        bad = ~shapely.is_valid(rings)
        if bad.any():
            rings[bad] = shapely.make_valid(rings[bad])
        for k, g in zip(polys.tolist(), rings.tolist(), strict=True):
            out[k] = g
    lines = np.flatnonzero(is_line)
    if lines.size:
        keep = is_line[owner]
        rank = np.cumsum(is_line) - 1
        strings = np.asarray(shapely.linestrings(coords[keep], indices=rank[owner[keep]]))
        widths = np.array([obstacles[k].width_m / 2.0 for k in lines.tolist()])
        bands = shapely.buffer(strings, widths, cap_style="flat", join_style="mitre")
        for k, g in zip(lines.tolist(), bands.tolist(), strict=True):
            out[k] = g
    return out


def _fresh_id(base: str, taken: set[str]) -> str:
    k, rid = 1, base
    while rid in taken:
        k += 1
        rid = f"{base}-{k}"
    taken.add(rid)
    return rid


def _ids(mission: Mission) -> set[str]:
    groups = (mission.routes, mission.obstacles, mission.nogo)
    world = (mission.world.obstacles, mission.world.hazards, mission.world.targets)
    return {item.id for g in (*groups, *world) for item in g}


def add_unknown_obstacles(mission: Mission, count: int, rng: np.random.Generator) -> WorldDraw:
    """Return the mission with ``count`` random unknown obstacles added to its world."""
    if count <= 0:
        return WorldDraw(mission)
    frame = LocalFrame(mission.origin.lat, mission.origin.lon)
    area = _area(mission, frame)
    shapely.prepare(area)
    x0, y0, x1, y1 = area.bounds
    taken = footprints(frame, (*mission.obstacles, *mission.world.obstacles))
    for t in mission.world.targets:
        taken.append(Point(*frame.to_local(t.lat, t.lon)).buffer(t.size_m / 2))
    taken.append(Point(0, 0).buffer(START_CLEAR_M - GAP_M))
    tree = shapely.STRtree(taken)
    placed_geoms: list[BaseGeometry] = []
    ids = _ids(mission)
    new: list[Obstacle] = []
    for _ in range(count):
        kind = KINDS[int(rng.choice(len(KINDS), p=[w for _, w in KINDS]))][0]
        shape, height = _shape(kind, rng)
        for _try in range(MAX_TRIES):
            cx, cy = float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1))
            cand = affinity.translate(shape, cx, cy)
            if not area.contains(cand):
                continue
            grown = cand.buffer(GAP_M)
            if len(tree.query(grown, predicate="intersects")) or any(
                grown.intersects(g) for g in placed_geoms
            ):
                continue
            placed_geoms.append(cand)
            oid = _fresh_id(f"campaign-{kind}-{len(new) + 1}", ids)
            new.append(
                Obstacle(  # type: ignore[arg-type]
                    id=oid,
                    kind=kind,
                    points=_ring(frame, cand),
                    height_m=round(height, 2),
                    properties={},
                )
            )
            break
        else:
            break  # no room left for even this one: the area is full
    world = mission.world.model_copy(update={"obstacles": (*mission.world.obstacles, *new)})
    return WorldDraw(mission.model_copy(update={"world": world}), unknown_placed=len(new))


def _metres_per_degree(frame: LocalFrame, lat: float, lon: float) -> tuple[float, float]:
    """Return the local scale (m per degree of longitude, of latitude) near a point."""
    d = 1e-4
    x0, y0 = frame.to_local(lat, lon)
    x1, _ = frame.to_local(lat, lon + d)
    _, y1 = frame.to_local(lat + d, lon)
    return (x1 - x0) / d, (y1 - y0) / d


def jitter_known_obstacles(mission: Mission, sigma_m: float, rng: np.random.Generator) -> Mission:
    """Return the mission whose known obstacles stand ``N(0, sigma)`` off their mapped place.

    The shift of metres is applied in degrees with the local scale at the origin: over a
    training ground of a few kilometres the scale changes by far less than a millimetre per
    metre of shift, and it keeps this step cheap for maps of hundreds of obstacles.
    """
    if sigma_m <= 0 or not mission.obstacles:
        return mission
    frame = LocalFrame(mission.origin.lat, mission.origin.lon)
    kx, ky = _metres_per_degree(frame, mission.origin.lat, mission.origin.lon)
    ids = _ids(mission)
    moved: list[Obstacle] = []
    mapped: list[NoGoArea] = []
    offsets = rng.normal(0.0, sigma_m, size=(len(mission.obstacles), 2))
    for ob, (dx, dy) in zip(mission.obstacles, offsets, strict=True):
        dlon, dlat = float(dx) / kx, float(dy) / ky
        pts = tuple(LatLon(lat=p.lat + dlat, lon=p.lon + dlon) for p in ob.points)
        moved.append(ob.model_copy(update={"points": pts}))
        nid = _fresh_id(f"{ob.id}.mapped"[:64], ids)
        if ob.shape == "polygon":
            outline = ob.points
        else:  # a line's mapped footprint is the line widened to its thickness
            ring = obstacle_polygon(frame, ob).simplify(0.05)
            if not isinstance(ring, Polygon) or ring.is_empty:
                continue
            outline = _ring(frame, ring)
        mapped.append(NoGoArea.model_construct(id=nid, name=ob.name, points=outline, properties={}))
    world = mission.world.model_copy(update={"obstacles": (*mission.world.obstacles, *moved)})
    return mission.model_copy(
        update={"obstacles": (), "nogo": (*mission.nogo, *mapped), "world": world}
    )
