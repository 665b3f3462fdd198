"""Random targets of a campaign run: threats of the survey's class where intelligence expects them.

``world.random_targets=N`` draws N targets of the survey's target class (DESIGN "Planner") and
puts them in the run's world, which only the simulator sees: the planner never knows where
they are, only where they are likely. Each target picks an interest area with probability
proportional to the area's ``value`` (an area's value is what all of it is worth, spread evenly
over it), then a point uniformly in the free part of that area. Without interest areas of
positive value the point is uniform in the survey area, or in the geofence when the survey has
none (the mission's bounding box grown by ``AREA_MARGIN_M`` without either). Areas are clipped
to the geofence, where the robot may go.

A target stands clear of every known and world obstacle (its footprint, a disc of its size,
does not touch one): a target inside a building could never be seen and would only measure the
draw. A target that finds no free place in ``MAX_TRIES`` draws inside its area is left out
(the placed count is reported). Without a survey the class is the survey's default (IED).
"""

from __future__ import annotations

import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.geometry import Point, Polygon
from shapely.geometry.base import BaseGeometry

from weed_core.campaign.world import MAX_TRIES, _area, _fresh_id, _ids, footprints
from weed_core.geo import LocalFrame
from weed_core.mission.model import SURVEY_TARGET_SIZES, LatLon, Mission, Survey, Target

MAX_RANDOM_TARGETS = 1000  # per run: the camera tests every target in every frame


def _polygon(frame: LocalFrame, points: tuple[LatLon, ...]) -> BaseGeometry:
    ring = [frame.to_local(p.lat, p.lon) for p in points]
    return Polygon(ring).buffer(0)


def target_regions(
    mission: Mission, frame: LocalFrame
) -> tuple[list[BaseGeometry], NDArray[np.float64]]:
    """Return the regions targets are drawn in (local metres) and each one's probability."""
    fence = None if mission.geofence is None else _polygon(frame, mission.geofence.points)

    def clipped(points: tuple[LatLon, ...]) -> BaseGeometry:
        region = _polygon(frame, points)
        return region if fence is None else region.intersection(fence)

    regions: list[BaseGeometry] = []
    weights: list[float] = []
    for ia in mission.interest_areas:
        region = clipped(ia.points)
        if ia.value > 0 and region.area > 0:
            regions.append(region)
            weights.append(ia.value)
    if not regions:
        survey = mission.survey
        if survey is not None and survey.area is not None:
            region = clipped(survey.area)
        else:
            region = _area(mission, frame)  # the geofence, else the grown bounding box
        if region.area <= 0:
            raise ValueError("world.random_targets: the survey area lies outside the geofence")
        regions, weights = [region], [1.0]
    w = np.asarray(weights, dtype=np.float64)
    return regions, w / w.sum()


def _uniform_in(
    region: BaseGeometry, clear: shapely.STRtree, radius: float, rng: np.random.Generator
) -> tuple[float, float] | None:
    """Return a point uniform in the free part of ``region`` (None after MAX_TRIES misses)."""
    x0, y0, x1, y1 = region.bounds
    for _ in range(MAX_TRIES):
        x, y = float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1))
        p = Point(x, y)
        if region.contains(p) and not len(clear.query(p.buffer(radius), predicate="intersects")):
            return x, y
    return None


def add_random_targets(
    mission: Mission, count: int, rng: np.random.Generator
) -> tuple[Mission, tuple[str, ...]]:
    """Return the mission with up to ``count`` random targets in its world, and their ids."""
    if count <= 0:
        return mission, ()
    frame = LocalFrame(mission.origin.lat, mission.origin.lon)
    survey = mission.survey or Survey()
    size_m, height_m = SURVEY_TARGET_SIZES[survey.target_class]
    regions, prob = target_regions(mission, frame)
    for r in regions:
        shapely.prepare(r)
    clear = shapely.STRtree(footprints(frame, (*mission.obstacles, *mission.world.obstacles)))
    ids = _ids(mission)
    new: list[Target] = []
    picks = rng.choice(len(regions), size=count, p=prob)
    for k in picks.tolist():
        at = _uniform_in(regions[k], clear, size_m / 2, rng)
        if at is None:
            continue
        lat, lon = frame.to_geodetic(*at)
        new.append(
            Target(  # type: ignore[arg-type]
                id=_fresh_id(f"campaign-target-{len(new) + 1}", ids),
                kind=survey.target_class,
                lat=lat,
                lon=lon,
                size_m=size_m,
                height_m=height_m,
                properties={},
            )
        )
    world = mission.world.model_copy(update={"targets": (*mission.world.targets, *new)})
    return mission.model_copy(update={"world": world}), tuple(t.id for t in new)
