"""Sonar ray casting and clearance against the obstacle edges near the robot.

Querying a spatial index for every sonar ranging is too slow for a simulator that must run at a
thousand times real time (about 300 us per sweep measured with an STRtree), so the edges within
``radius_m`` of a centre are cut out once and reused until the robot has moved ``refresh_m``.
The cache also knows the distance from its centre to the nearest edge, which gives a cheap lower
bound on the robot's clearance: most of the time nothing is near and no ray is cast at all.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

F64 = npt.NDArray[np.float64]

# Below this many edges a plain-Python loop beats numpy's per-call overhead.
_PY_EDGES = 6
# Compiled (this module is then an extension, not a .py file), a scalar loop beats numpy's
# per-call overhead up to many more edges. The loops do numpy's arithmetic in numpy's order, so
# the results have the same bits either way (tests/sim/test_sim_world.py proves it): the run does
# not depend on which path ran, and the plain-Python build keeps numpy above six edges.
_SCALAR_EDGES = _PY_EDGES if __file__.endswith(".py") else 64


class EdgeCache:
    """Obstacle edges within ``radius_m`` of a centre, refreshed as the robot moves."""

    def __init__(
        self, ex1: F64, ey1: F64, ex2: F64, ey2: F64, radius_m: float, refresh_m: float
    ) -> None:
        self._all = (ex1, ey1, ex2, ey2)
        self._bx0 = np.minimum(ex1, ex2)
        self._bx1 = np.maximum(ex1, ex2)
        self._by0 = np.minimum(ey1, ey2)
        self._by1 = np.maximum(ey1, ey2)
        self.radius_m = radius_m
        self.refresh_m = refresh_m
        self.cx = math.inf
        self.cy = math.inf
        self.nearest_m = math.inf  # centre to the nearest cached edge
        self.count = 0
        self.x1 = self.y1 = self.dx = self.dy = np.zeros(0)
        self.py: list[tuple[float, float, float, float]] = []
        self.refreshes = 0

    def update(self, x_m: float, y_m: float) -> None:
        """Refresh the cache if the robot has moved more than ``refresh_m`` from its centre."""
        if (x_m - self.cx) ** 2 + (y_m - self.cy) ** 2 <= self.refresh_m**2:
            return
        self.refreshes += 1
        self.cx, self.cy = x_m, y_m
        r = self.radius_m
        ex1, ey1, ex2, ey2 = self._all
        sel = np.nonzero(
            (self._bx1 >= x_m - r)
            & (self._bx0 <= x_m + r)
            & (self._by1 >= y_m - r)
            & (self._by0 <= y_m + r)
        )[0]
        self.x1, self.y1 = ex1[sel], ey1[sel]
        self.dx, self.dy = ex2[sel] - self.x1, ey2[sel] - self.y1
        self.count = len(sel)
        self.py = list(
            zip(self.x1.tolist(), self.y1.tolist(), self.dx.tolist(), self.dy.tolist(), strict=True)
        )
        self.nearest_m = min(self.distance(x_m, y_m), r) if self.count else r

    def clearance_bound(self, x_m: float, y_m: float) -> float:
        """Return a lower bound on the distance from the point to any obstacle edge."""
        return self.nearest_m - math.hypot(x_m - self.cx, y_m - self.cy)

    def distance(self, x_m: float, y_m: float) -> float:
        """Return the exact distance from the point to the nearest cached edge (inf if none)."""
        if self.count == 0:
            return math.inf
        if self.count <= _PY_EDGES:
            best = math.inf
            for x1, y1, dx, dy in self.py:
                ll = dx * dx + dy * dy
                t = ((x_m - x1) * dx + (y_m - y1) * dy) / ll if ll > 0 else 0.0
                t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
                # a ** 2 is pow(a, 2.0), which is not always a * a in the last bit; math.pow
                # is that C call compiled, where ** is a generic power on boxed floats.
                d2 = math.pow(x1 + t * dx - x_m, 2.0) + math.pow(y1 + t * dy - y_m, 2.0)
                if d2 < best:  # min() of two floats is a Python call when compiled
                    best = d2
            return math.sqrt(best)
        if self.count <= _SCALAR_EDGES:
            return _numpy_formula_scalar(self.py, x_m, y_m)
        apx, apy = x_m - self.x1, y_m - self.y1
        all_ = self.dx * self.dx + self.dy * self.dy
        at = np.clip((apx * self.dx + apy * self.dy) / np.where(all_ > 0, all_, 1.0), 0.0, 1.0)
        return float(np.sqrt(np.min((at * self.dx - apx) ** 2 + (at * self.dy - apy) ** 2)))

    def nearest_point(self, x_m: float, y_m: float) -> tuple[float, float, float]:
        """Return (distance, x, y) of the nearest point on a cached edge (inf, x, y if none)."""
        if self.count == 0:
            return math.inf, x_m, y_m
        apx, apy = x_m - self.x1, y_m - self.y1
        all_ = self.dx * self.dx + self.dy * self.dy
        at = np.clip((apx * self.dx + apy * self.dy) / np.where(all_ > 0, all_, 1.0), 0.0, 1.0)
        d2 = (at * self.dx - apx) ** 2 + (at * self.dy - apy) ** 2
        j = int(np.argmin(d2))
        px = float(self.x1[j] + at[j] * self.dx[j])
        py = float(self.y1[j] + at[j] * self.dy[j])
        return math.sqrt(float(d2[j])), px, py


def _numpy_formula_scalar(
    edges: list[tuple[float, float, float, float]], x: float, y: float
) -> float:
    """Return the distance to the nearest edge with :meth:`EdgeCache.distance`'s numpy formula.

    ``edges`` are (x1, y1, dx, dy); the same operations in the same order as the array
    expression (``a ** 2`` on an array is ``a * a``), one edge at a time.
    """
    best = math.inf
    for x1, y1, dx, dy in edges:
        apx, apy = x - x1, y - y1
        ll = dx * dx + dy * dy
        t = (apx * dx + apy * dy) / (ll if ll > 0 else 1.0)
        t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
        ex, ey = t * dx - apx, t * dy - apy
        d2 = ex * ex + ey * ey
        if d2 < best:
            best = d2
    return math.sqrt(best)


def cast_rays(
    cache: EdgeCache,
    ox: float,
    oy: float,
    cos_dirs: list[float],
    sin_dirs: list[float],
    max_range_m: float,
    bound_checked: bool = False,
) -> float | None:
    """Return the nearest hit over a fan of rays from (ox, oy), or None within ``max_range_m``.

    ``bound_checked``: the caller has found an edge cached and the clearance bound within
    ``max_range_m`` (the sonar does, before it builds the fan), so the test is not repeated.
    """
    if not bound_checked and (cache.count == 0 or cache.clearance_bound(ox, oy) > max_range_m):
        return None
    best = math.inf
    # The scalar loop finds the same minimum as the array expression (same operations per ray
    # and edge; min over the hits): used up to _SCALAR_EDGES, where it is faster compiled.
    if cache.count <= _SCALAR_EDGES:
        n = len(cos_dirs)
        for x1, y1, ex, ey in cache.py:
            qx, qy = x1 - ox, y1 - oy
            for k in range(n):  # indexed, not zipped: a C loop when compiled
                cx, sy = cos_dirs[k], sin_dirs[k]
                den = cx * ey - sy * ex
                if den == 0.0:
                    continue
                t = (qx * ey - qy * ex) / den
                if t < 0.0 or t >= best:
                    continue
                u = (qx * sy - qy * cx) / den
                if 0.0 <= u <= 1.0:
                    best = t
    else:
        dxs = np.asarray(cos_dirs)[:, None]
        dys = np.asarray(sin_dirs)[:, None]
        aqx, aqy = cache.x1 - ox, cache.y1 - oy
        aden = dxs * cache.dy - dys * cache.dx
        with np.errstate(divide="ignore", invalid="ignore"):
            at = (aqx * cache.dy - aqy * cache.dx) / aden
            au = (aqx * dys - aqy * dxs) / aden
        ok = (aden != 0.0) & (at >= 0.0) & (au >= 0.0) & (au <= 1.0)
        if ok.any():
            best = float(np.min(at[ok]))
    return best if best <= max_range_m else None


def slide(
    cache: EdgeCache, r: float, x: float, y: float, nx: float, ny: float
) -> tuple[float, float, float]:
    """Return where a step from (x, y) to (nx, ny) ends against an obstacle, and its clearance.

    The body is a disc of radius ``r``: the part of the step into the obstacle (along the normal
    from its nearest point) is removed, so the body slides along it; a slide that still ends
    inside (a corner, a bend) is pushed out along the normal there, or the step is undone.
    Local metres; the clearance is to the centre (not less ``r``), as ``distance`` gives it.
    """
    d, px, py = cache.nearest_point(nx, ny)
    ux, uy = (nx - px, ny - py) if d > 1e-9 else (x - px, y - py)
    n = math.hypot(ux, uy)
    if n < 1e-12:
        return x, y, cache.distance(x, y)
    ux, uy = ux / n, uy / n
    mx, my = nx - x, ny - y
    into = mx * ux + my * uy
    if into < 0.0:
        mx, my = mx - into * ux, my - into * uy
    sx, sy = x + mx, y + my
    ds, qx, qy = cache.nearest_point(sx, sy)
    if ds < r:
        if ds > 1e-9:
            sx += (r - ds) * (sx - qx) / ds
            sy += (r - ds) * (sy - qy) / ds
            ds = cache.distance(sx, sy)
        if ds < r - 1e-9:
            return x, y, cache.distance(x, y)
    return sx, sy, ds
