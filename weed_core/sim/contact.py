"""Contact between the robot's body and the obstacle edges: a step that would enter one slides.

The body is a disc of radius ``r`` round the pivot centre. A step that ends closer than ``r``
to an edge loses its component into the obstacle (along the normal from the edge's nearest
point), so the body slides along it; a slide that still ends inside (a corner, a bend) is pushed
out along the normal there, or the step is undone when even that fails.
"""

from __future__ import annotations

import math

from weed_core.world.raycast import EdgeCache


def slide(
    cache: EdgeCache, r: float, x: float, y: float, nx: float, ny: float
) -> tuple[float, float, float]:
    """Return where a step from (x, y) to (nx, ny) ends against an obstacle, and its clearance.

    Distances are in local metres; the clearance returned is to the pivot centre (not less the
    body radius), as :meth:`EdgeCache.distance` gives it.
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
