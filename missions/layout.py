"""Lay out an example mission in local metres: routes, obstacles, world, kept clear of legs.

Used by ``make_examples.py``; items are placed in a local frame (x east, y north, metres) at
a corner of the area and converted with :class:`weed_core.geo.LocalFrame`, scattered ones from
a seeded generator. The mission's origin is the primary route's first waypoint, where the
simulator starts the robot.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
from shapely.geometry import LineString, Polygon

from weed_core.geo import LocalFrame
from weed_core.mission.model import Mission

XY = tuple[float, float]


class Layout:
    """Collects a mission as plain data while items are placed in local metres."""

    def __init__(self, name: str, origin_lat: float, origin_lon: float, seed: int) -> None:
        self.frame = LocalFrame(origin_lat, origin_lon)
        self.rng = np.random.default_rng(seed)
        self.doc: dict[str, Any] = {
            "format": "weed-mission",
            "version": 1,
            "name": name,
            "origin": {"lat": origin_lat, "lon": origin_lon},
            "routes": [],
            "obstacles": [],
            "nogo": [],
            "world": {"obstacles": [], "hazards": [], "targets": []},
            "settings": {},
        }
        self.legs: list[LineString] = []  # every route leg, for clearance
        self.placed: list[Polygon] = []  # every obstacle so far, to avoid overlaps
        self.counts: dict[str, int] = {}

    # --- conversion -------------------------------------------------------------------

    def ll(self, x: float, y: float) -> dict[str, float]:
        lat, lon = self.frame.to_geodetic(x, y)
        return {"lat": round(lat, 8), "lon": round(lon, 8)}

    def _id(self, prefix: str) -> str:
        self.counts[prefix] = self.counts.get(prefix, 0) + 1
        return f"{prefix}-{self.counts[prefix]}"

    # --- routes -----------------------------------------------------------------------

    def route(self, route_id: str, name: str, points: Sequence[XY], **extra: Any) -> list[Any]:
        """Add a route through local points; return its waypoint dicts for tweaking."""
        waypoints = [self.ll(x, y) for x, y in points]
        if not self.doc["routes"]:
            # the simulator starts the robot at the origin: make that the primary's start
            self.doc["origin"] = dict(waypoints[0])
        self.doc["routes"].append({"id": route_id, "name": name, **extra, "waypoints": waypoints})
        self.legs += [LineString([a, b]) for a, b in itertools.pairwise(points)]
        return waypoints

    # --- shapes -------------------------------------------------------------------------

    @staticmethod
    def rect(cx: float, cy: float, w: float, h: float, angle_deg: float = 0.0) -> list[XY]:
        c, s = math.cos(math.radians(angle_deg)), math.sin(math.radians(angle_deg))
        corners = [(-w / 2, -h / 2), (w / 2, -h / 2), (w / 2, h / 2), (-w / 2, h / 2)]
        return [(cx + c * x - s * y, cy + s * x + c * y) for x, y in corners]

    @staticmethod
    def round_shape(cx: float, cy: float, r: float, n: int = 8) -> list[XY]:
        return [
            (cx + r * math.cos(2 * math.pi * k / n), cy + r * math.sin(2 * math.pi * k / n))
            for k in range(n)
        ]

    def clear(self, ring: Sequence[XY], clearance_m: float) -> bool:
        """Tell whether a polygon keeps its distance from routes and other obstacles."""
        poly = Polygon(ring)
        if any(leg.distance(poly) < clearance_m for leg in self.legs):
            return False
        return not any(p.distance(poly) < 0.5 for p in self.placed)

    # --- items --------------------------------------------------------------------------

    def obstacle(self, kind: str, ring: Sequence[XY], height_m: float, name: str = "") -> None:
        self.placed.append(Polygon(ring))
        self.doc["obstacles"].append(
            {
                "id": self._id(kind),
                "name": name,
                "kind": kind,
                "points": [self.ll(x, y) for x, y in ring],
                "height_m": height_m,
            }
        )

    def line_obstacle(
        self,
        kind: str,
        line: Sequence[XY],
        width_m: float,
        height_m: float,
        name: str = "",
        world: bool = False,
    ) -> None:
        item = {
            "id": self._id(kind),
            "name": name,
            "kind": kind,
            "shape": "line",
            "points": [self.ll(x, y) for x, y in line],
            "width_m": width_m,
            "height_m": height_m,
        }
        (self.doc["world"]["obstacles"] if world else self.doc["obstacles"]).append(item)

    def world_obstacle(self, kind: str, ring: Sequence[XY], height_m: float, name: str) -> None:
        self.doc["world"]["obstacles"].append(
            {
                "id": self._id(f"unknown-{kind}"),
                "name": name,
                "kind": kind,
                "points": [self.ll(x, y) for x, y in ring],
                "height_m": height_m,
            }
        )

    def hazard(self, kind: str, ring: Sequence[XY], name: str) -> None:
        self.doc["world"]["hazards"].append(
            {
                "id": self._id(kind),
                "name": name,
                "kind": kind,
                "points": [self.ll(x, y) for x, y in ring],
            }
        )

    def target(
        self, kind: str, x: float, y: float, name: str, size_m: float, height_m: float
    ) -> None:
        self.doc["world"]["targets"].append(
            {
                "id": self._id(kind),
                "name": name,
                "kind": kind,
                **self.ll(x, y),
                "size_m": size_m,
                "height_m": height_m,
            }
        )

    def nogo(self, name: str, ring: Sequence[XY]) -> None:
        self.doc["nogo"].append(
            {"id": self._id("nogo"), "name": name, "points": [self.ll(x, y) for x, y in ring]}
        )

    def geofence(self, x0: float, y0: float, x1: float, y1: float) -> None:
        ring = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
        self.doc["geofence"] = {"points": [self.ll(x, y) for x, y in ring]}

    # --- scattering ---------------------------------------------------------------------

    def scatter(
        self,
        kind: str,
        count: int,
        box: tuple[float, float, float, float],
        clearance_m: float,
        make: Any,
        height: tuple[float, float],
    ) -> int:
        """Place up to ``count`` items at random in a box, each clear of routes and others."""
        x0, y0, x1, y1 = box
        placed = 0
        for _ in range(count * 30):
            if placed == count:
                break
            x, y = self.rng.uniform(x0, x1), self.rng.uniform(y0, y1)
            ring = make(x, y)
            if self.clear(ring, clearance_m):
                self.obstacle(kind, ring, round(float(self.rng.uniform(*height)), 1))
                placed += 1
        return placed

    def tree(self, x: float, y: float) -> list[XY]:
        return self.round_shape(x, y, float(self.rng.uniform(1.5, 3.0)))

    def shrub(self, x: float, y: float) -> list[XY]:
        return self.round_shape(x, y, float(self.rng.uniform(0.6, 1.4)), 6)

    def car(self, x: float, y: float, angle: float | None = None) -> list[XY]:
        a = float(self.rng.uniform(0, 180)) if angle is None else angle
        return self.rect(x, y, 4.5, 1.8, a)

    def along(self, a: XY, b: XY, step_m: float, offset_m: float) -> Iterable[tuple[XY, float]]:
        """Yield points every step along a segment, offset to its left, with its heading."""
        dx, dy = b[0] - a[0], b[1] - a[1]
        length = math.hypot(dx, dy)
        ux, uy = dx / length, dy / length
        heading = math.degrees(math.atan2(dy, dx))
        s = step_m / 2
        while s < length:
            yield (a[0] + ux * s - uy * offset_m, a[1] + uy * s + ux * offset_m), heading
            s += step_m

    def finish(self, description: str, **settings: Any) -> Mission:
        self.doc["description"] = description
        self.doc["settings"] = settings
        return Mission.model_validate(self.doc)
