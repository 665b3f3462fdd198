"""A synthetic finale (2 x 2 km) for the benchmark when missions/mod-finale is not there.

Village blocks of buildings along the primary route, cars and trees scattered, a fence across
the primary a third of the way between two buildings, two backup routes, targets, maximum speed.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from weed_core.geo import LocalFrame
from weed_core.mission.model import Mission

ORIGIN = (51.18, -2.03)


def finale_mission(n_obstacles: int = 300, seed: int = 0) -> Mission:
    """Build the synthetic finale."""
    frame = LocalFrame(*ORIGIN)
    rng = np.random.default_rng(seed)

    def ll(x: float, y: float) -> dict[str, float]:
        lat, lon = frame.to_geodetic(x, y)
        return {"lat": lat, "lon": lon}

    def rect(oid: str, cx: float, cy: float, w: float, h: float, a: float, **kw: Any) -> Any:
        c, s = math.cos(a), math.sin(a)
        pts = [(-w / 2, -h / 2), (w / 2, -h / 2), (w / 2, h / 2), (-w / 2, h / 2)]
        return {
            "id": oid,
            "points": [ll(cx + c * px - s * py, cy + s * px + c * py) for px, py in pts],
            **kw,
        }

    primary = [(0, 0), (600, 100), (700, 700), (1300, 800), (1800, 1800)]
    backup1 = [(0, 0), (500, -150), (1000, 200), (1500, 600), (1800, 1800)]
    backup2 = [(0, 0), (-100, 900), (900, 1700), (1800, 1800)]
    obstacles = []
    kinds = [("building", 10, 8, 6), ("vehicle", 4.5, 1.8, 1.5), ("tree", 3, 3, 8)]
    i = 0
    while len(obstacles) < n_obstacles:
        x, y = rng.uniform(-200, 2000, size=2)
        # keep the routes' corridors open (the planner routed around what it knew)
        near = min(
            _seg_dist(x, y, r[k], r[k + 1])
            for r in (primary, backup1, backup2)
            for k in range(len(r) - 1)
        )
        if near < 15:
            continue
        kind, w, h, height = kinds[i % 3]
        obstacles.append(
            rect(f"ob{i}", x, y, w, h, rng.uniform(0, math.pi), kind=kind, height_m=height)
        )
        i += 1
    # the fence: between two buildings across the primary, a third of the way along
    fx, fy = 650, 400
    world_obs = [
        {
            "id": "fence",
            "kind": "fence",
            "shape": "line",
            "points": [ll(fx - 30, fy), ll(fx + 30, fy)],
            "width_m": 0.1,
            "height_m": 1.8,
        }
    ]
    obstacles.append(rect("house-w", fx - 40, fy, 20, 14, 0.0, kind="building", height_m=7))
    obstacles.append(rect("house-e", fx + 40, fy, 20, 14, 0.0, kind="building", height_m=7))
    targets = [
        {"id": f"ied{k}", "kind": "ied", **ll(float(x), float(y)), "size_m": 0.5, "height_m": 0.2}
        for k, (x, y) in enumerate(rng.uniform(0, 1800, size=(20, 2)))
    ]

    def route(rid: str, pts: list[tuple[int, int]]) -> dict[str, Any]:
        return {"id": rid, "speed": "maximum", "waypoints": [ll(x, y) for x, y in pts]}

    return Mission.model_validate(
        {
            "name": "synthetic finale",
            "origin": {"lat": ORIGIN[0], "lon": ORIGIN[1]},
            "routes": [
                route("primary", primary),
                route("backup-1", backup1),
                route("backup-2", backup2),
            ],
            "obstacles": obstacles,
            "world": {"obstacles": world_obs, "targets": targets},
            "settings": {"time_budget_s": 3600},
        }
    )


def _seg_dist(x: float, y: float, a: tuple[int, int], b: tuple[int, int]) -> float:
    dx, dy = b[0] - a[0], b[1] - a[1]
    t = max(0.0, min(1.0, ((x - a[0]) * dx + (y - a[1]) * dy) / (dx * dx + dy * dy)))
    return math.hypot(a[0] + t * dx - x, a[1] + t * dy - y)
