"""Where to look: interest cells with values, and candidate scan points that see them.

The model. The survey's value lives in *interest cells*: a square grid (side a third of the
identification range) over each interest area, clipped to the survey area; an area's value is
spread over its surface: the share of it inside the survey area is divided equally among the
area's cells, and cells inside known obstacles (where no target can stand) are dropped with
their share. A point of interest
with a value is one cell of that value. Without interest areas and valued points, the whole
survey area is one interest area of value 1. A cell is *covered* when some scan point of the
plan is within the identification range of the chosen class (the Johnson range,
:func:`weed_core.sensors.camera.johnson_range_m`) and in line of sight of the cell's centre
(known obstacles at least 1 m tall block it, fences and vegetation do not). A cell counts once,
however many scans see it.

Candidates are positions in free space on a grid of spacing 0.7 x the range over the cells
(plus rings around valued points), each with the set of cells it covers. The orienteering
solver adds prizes, so prizes must not count a cell twice: the candidates are chosen greedily
by *marginal* value (a cell already covered by a better candidate adds nothing), and a
candidate's prize is its marginal value when chosen. For any set of chosen candidates the sum
of their prizes is then at most the value they really cover, so the solver never overrates a
route; the plan's reported coverage is re-scored on the union of the visited scans' cells. The
greedy also weighs value by travel: a candidate's worth is divided by ``1 + distance from home
/ reach``, so the few hundred offered to the solver are not all at the far side of a uniform
area (without it, ties were broken by grid order).
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import shapely
from scipy.spatial import cKDTree
from shapely.geometry.base import BaseGeometry

from weed_core.mission.model import SURVEY_TARGET_SIZES, Mission
from weed_core.planner.errors import PlanCancelled, PlanError
from weed_core.planner.geometry import PlanGeometry
from weed_core.robot.config import CameraConfig
from weed_core.sensors.camera import johnson_range_m

F64 = npt.NDArray[np.float64]
I64 = npt.NDArray[np.int64]
CELL_FRACTION = 1.0 / 3.0  # cell side as a share of the identification range
GRID_FRACTION = 0.7  # candidate grid spacing as a share of the range
MAX_CELLS = 400_000  # the cell grid refuses to grow past this (memory, time)
MAX_POSITIONS = 60_000  # candidate positions tested for line of sight


@dataclass(frozen=True)
class Cells:
    """Interest cells: ``xy`` (C, 2) float64 m, ``value`` (C,) float64 >= 0, ``side_m``."""

    xy: F64
    value: F64
    side_m: float

    @property
    def total(self) -> float:
        """Value of all cells together."""
        return float(self.value.sum())


@dataclass(frozen=True)
class Candidates:
    """Candidate scan points: ``xy`` (N, 2) m, ``covers`` (cells each sees), ``prize`` (N,)."""

    xy: F64
    covers: tuple[I64, ...]
    prize: F64


def identification_range_m(camera: CameraConfig, target_class: str) -> float:
    """Return the range within which the camera identifies the class (Johnson, capped by lens)."""
    size_m, height_m = SURVEY_TARGET_SIZES[target_class]
    return min(
        camera.identify_range_m, johnson_range_m(camera, size_m, height_m, camera.identify_px)
    )


def _grid_in(area: BaseGeometry, side_m: float) -> F64:
    """Return the centres of a square grid of this side that lie in the area."""
    x0, y0, x1, y1 = area.bounds
    nx, ny = max(1, math.ceil((x1 - x0) / side_m)), max(1, math.ceil((y1 - y0) / side_m))
    if nx * ny > MAX_CELLS:
        raise PlanError(
            "interest areas",
            "points",
            f"{nx * ny} cells of {side_m:.1f} m (a third of the identification range) over the "
            f"interest areas, over the planner's {MAX_CELLS}: draw smaller interest areas or "
            "a smaller survey area, or survey a larger target class",
        )
    gx = x0 + side_m * (np.arange(nx) + 0.5)
    gy = y0 + side_m * (np.arange(ny) + 0.5)
    xx, yy = np.meshgrid(gx, gy)
    xy = np.column_stack([xx.ravel(), yy.ravel()])
    inside = shapely.contains_xy(area, xy[:, 0], xy[:, 1])
    return np.asarray(xy[inside])


def interest_cells(mission: Mission, geom: PlanGeometry, range_m: float) -> Cells:
    """Grid the interest areas (or the survey area) and the valued points into cells."""
    side = max(1.0, range_m * CELL_FRACTION)
    parts: list[tuple[F64, F64]] = []
    areas: list[tuple[str, BaseGeometry, float]] = [
        (f"interest area {a.id!r}", geom.polygon(a.points), a.value)
        for a in mission.interest_areas
        if a.value > 0.0
    ]
    pois = [p for p in mission.points_of_interest if p.value > 0.0]
    if not areas and not pois and not mission.interest_areas:
        areas = [("survey", geom.survey, 1.0)]
    for label, shape, value in areas:
        clipped = shape.intersection(geom.survey)
        if clipped.area <= 0.0:
            raise PlanError(
                label,
                "points",
                "lies wholly outside the survey area and geofence: move it inside or remove it",
            )
        xy = _grid_in(clipped, side)
        if len(xy) == 0:  # smaller than a cell: one cell at its centre carries it all
            c = clipped.representative_point()
            xy = np.array([[c.x, c.y]])
        # The value inside the survey area, shared equally by its cells (those inside an
        # obstacle are dropped next, with their share).
        per_cell = float(value * clipped.area / shape.area) / len(xy)
        if geom.footprints is not None:
            xy = xy[~shapely.contains_xy(geom.footprints, xy[:, 0], xy[:, 1])]
        parts.append((xy, np.full(len(xy), per_cell)))
    for poi in pois:
        x, y = geom.local(poi)
        if not shapely.contains_xy(geom.survey, x, y):
            continue  # outside the survey area: not asked for
        parts.append((np.array([[x, y]]), np.array([poi.value])))
    if not parts:
        raise PlanError(
            "interest areas", "value", "every interest area has value 0: nothing to find"
        )
    xy = np.concatenate([p[0] for p in parts])
    values = np.concatenate([p[1] for p in parts])
    if len(xy) == 0:
        raise PlanError("interest areas", "points", "every interest cell lies inside an obstacle")
    return Cells(xy, values, side)


def _positions(geom: PlanGeometry, cells: Cells, range_m: float) -> F64:
    """Return candidate positions in free space near the cells."""
    step = max(1.0, range_m * GRID_FRACTION)
    x0, y0 = cells.xy.min(axis=0) - range_m
    x1, y1 = cells.xy.max(axis=0) + range_m
    n = math.ceil((x1 - x0) / step) * math.ceil((y1 - y0) / step)
    step *= max(1.0, math.sqrt(n / MAX_POSITIONS))  # coarser rather than too many
    gx = np.arange(x0 + step / 2, x1, step)
    gy = np.arange(y0 + step / 2, y1, step)
    xx, yy = np.meshgrid(gx, gy)
    xy = np.column_stack([xx.ravel(), yy.ravel()])
    xy = xy[shapely.contains_xy(geom.free, xy[:, 0], xy[:, 1])]
    # only positions with some cell in range
    dist, _ = cKDTree(cells.xy).query(xy, distance_upper_bound=range_m)
    xy = xy[np.isfinite(dist)]
    # A ring around each heavy cell (a valued point, a small area): the grid may miss it.
    heavy: F64 = cells.xy[cells.value >= np.percentile(cells.value, 99)]
    if len(cells.xy) >= 2000:
        heavy = heavy[:0]  # a large grid is dense enough already
    ring = [
        (cx + 0.5 * range_m * math.cos(a), cy + 0.5 * range_m * math.sin(a))
        for cx, cy in heavy
        for a in np.linspace(0, 2 * math.pi, 8, endpoint=False)
    ]
    if ring:
        extra = np.array(ring)
        extra = extra[shapely.contains_xy(geom.free, extra[:, 0], extra[:, 1])]
        xy = np.concatenate([xy, extra])
    return xy


def _coverage(geom: PlanGeometry, xy: F64, cells: Cells, range_m: float) -> list[I64]:
    """Return, for each position, the cells within range and in line of sight."""
    tree = cKDTree(cells.xy)
    near = tree.query_ball_point(xy, range_m)
    owner = np.repeat(np.arange(len(xy)), [len(n) for n in near])
    cell = np.fromiter((c for n in near for c in n), dtype=np.int64, count=len(owner))
    if geom.sight is not None and len(owner):
        lines = shapely.linestrings(np.stack([xy[owner], cells.xy[cell]], axis=1))
        seen = ~shapely.intersects(geom.sight, lines)
        owner, cell = owner[seen], cell[seen]
    order = np.argsort(owner, kind="stable")
    owner, cell = owner[order], cell[order]
    bounds = np.searchsorted(owner, np.arange(len(xy) + 1))
    return [cell[bounds[k] : bounds[k + 1]] for k in range(len(xy))]


def choose_candidates(
    geom: PlanGeometry,
    cells: Cells,
    range_m: float,
    count: int,
    home_xy: tuple[float, float],
    reach_m: float,
    cancelled: Callable[[], bool] = lambda: False,
) -> Candidates:
    """Pick up to ``count`` candidate scan points greedily by marginal value (module docstring)."""
    xy = _positions(geom, cells, range_m)
    if cancelled():
        raise PlanCancelled("candidate scan points")
    covers = _coverage(geom, xy, cells, range_m) if len(xy) else []
    if cancelled():
        raise PlanCancelled("candidate scan points")
    dist = np.hypot(xy[:, 0] - home_xy[0], xy[:, 1] - home_xy[1]) if len(xy) else np.zeros(0)
    weight = 1.0 / (1.0 + dist / max(reach_m, 1.0))
    covered = np.zeros(len(cells.xy), dtype=bool)
    heap = [
        (-float(cells.value[c].sum()) * w, k)
        for k, (c, w) in enumerate(zip(covers, weight, strict=False))
    ]
    heapq.heapify(heap)
    chosen: list[int] = []
    prizes: list[float] = []
    while heap and len(chosen) < count:
        _neg, k = heapq.heappop(heap)
        c = covers[k]
        gain = float(cells.value[c[~covered[c]]].sum())
        if gain <= 1e-12:
            continue
        if heap and gain * weight[k] < -heap[0][0] - 1e-12:
            heapq.heappush(heap, (-gain * weight[k], k))  # stale: re-queue at its true worth
            continue
        chosen.append(k)
        prizes.append(gain)
        covered[c] = True
    if not chosen:
        raise PlanError(
            "survey",
            "area",
            "no free position sees any interest cell: the areas lie inside or behind "
            "obstacles, or free space does not reach them",
        )
    idx = np.array(chosen)
    return Candidates(xy[idx], tuple(covers[k] for k in chosen), np.array(prizes))


def covered_value(cells: Cells, covers: list[I64] | tuple[I64, ...]) -> float:
    """Return the value of the union of the given cell sets (each cell counted once)."""
    if not covers:
        return 0.0
    union = np.unique(np.concatenate(covers))
    return float(cells.value[union].sum())
