"""A finale-sized synthetic village for the planner: 2 x 2 km, buildings, interest areas.

Buildings (8-25 m, 4-9 m tall, any heading) are scattered over a 2 km square geofence, denser
in a few village blocks; interest areas (a market, a compound, a crossroads, a farm) carry
values; home sits in a corner. No routes are planned by hand: the one route is a placeholder
that the planner replaces.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from shapely.geometry import Point, Polygon

from weed_core.geo import LocalFrame
from weed_core.mission.model import Mission

ORIGIN = (51.17, -2.04)
SIDE_M = 2000.0
INTEREST = (  # name, centre x, y, half side, value
    ("market", 700.0, 800.0, 90.0, 5.0),
    ("compound", 1500.0, 1400.0, 70.0, 4.0),
    ("crossroads", 1100.0, 400.0, 60.0, 3.0),
    ("farm", 350.0, 1600.0, 130.0, 2.0),
)


def village_mission(n_buildings: int = 200, seed: int = 0, target_class: str = "person") -> Mission:
    """Build the synthetic village mission (planner inputs only, no hand-made plan)."""
    frame = LocalFrame(*ORIGIN)
    rng = np.random.default_rng(seed)

    def ll(x: float, y: float) -> dict[str, float]:
        lat, lon = frame.to_geodetic(x, y)
        return {"lat": lat, "lon": lon}

    placed: list[Polygon] = []
    buildings: list[dict[str, Any]] = []
    blocks = [(c[1], c[2], c[3] * 1.6) for c in INTEREST] + [(1000.0, 1000.0, 400.0)]
    while len(buildings) < n_buildings:
        if rng.uniform() < 0.6:
            cx, cy, r = blocks[int(rng.integers(len(blocks)))]
            x, y = cx + rng.uniform(-r, r), cy + rng.uniform(-r, r)
        else:
            x, y = rng.uniform(40, SIDE_M - 40, size=2)
        w, h, a = rng.uniform(8, 25), rng.uniform(8, 18), rng.uniform(0, math.pi)
        c, s = math.cos(a), math.sin(a)
        corners = [(-w / 2, -h / 2), (w / 2, -h / 2), (w / 2, h / 2), (-w / 2, h / 2)]
        pts = [(x + c * px - s * py, y + s * px + c * py) for px, py in corners]
        poly = Polygon(pts)
        if Point(0, 0).distance(poly) < 60 or any(poly.distance(p) < 6 for p in placed):
            continue
        if not all(0 < px < SIDE_M and 0 < py < SIDE_M for px, py in pts):
            continue
        placed.append(poly)
        buildings.append(
            {
                "id": f"house-{len(buildings)}",
                "kind": "building",
                "height_m": float(rng.uniform(4, 9)),
                "points": [ll(px, py) for px, py in pts],
            }
        )
    interest = [
        {
            "id": name,
            "name": name.title(),
            "value": value,
            "points": [ll(x - r, y - r), ll(x + r, y - r), ll(x + r, y + r), ll(x - r, y + r)],
        }
        for name, x, y, r, value in INTEREST
    ]
    m = 10.0
    fence = [ll(-m, -m), ll(SIDE_M + m, -m), ll(SIDE_M + m, SIDE_M + m), ll(-m, SIDE_M + m)]
    return Mission.model_validate(
        {
            "name": "synthetic village (planner bench)",
            "origin": {"lat": ORIGIN[0], "lon": ORIGIN[1]},
            "routes": [{"id": "primary", "waypoints": [ll(20, 20)]}],
            "obstacles": buildings,
            "geofence": {"points": fence},
            "interest_areas": interest,
            "survey": {"target_class": target_class},
            "settings": {"time_budget_s": 3600},
        }
    )
