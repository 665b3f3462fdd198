"""Small missions built in local metres for the simulator tests (before and beside missions/)."""

from __future__ import annotations

from typing import Any

from weed_core.geo import LocalFrame
from weed_core.mission.model import Mission

ORIGIN = (51.18, -2.03)  # near Copehill Down
FRAME = LocalFrame(*ORIGIN)


def ll(x_m: float, y_m: float) -> dict[str, float]:
    """Return a lat/lon dict for a local point."""
    lat, lon = FRAME.to_geodetic(x_m, y_m)
    return {"lat": lat, "lon": lon}


def route(rid: str, pts: list[tuple[float, float]], **kw: Any) -> dict[str, Any]:
    """Return a route dict through local points; ``wp`` overrides per waypoint (list of dicts)."""
    extra = kw.pop("wp", None) or [{} for _ in pts]
    return {
        "id": rid,
        "waypoints": [{**ll(*p), **e} for p, e in zip(pts, extra, strict=True)],
        **kw,
    }


def box(oid: str, x0: float, y0: float, x1: float, y1: float, **kw: Any) -> dict[str, Any]:
    """Return a rectangular polygon obstacle dict."""
    pts = [ll(x0, y0), ll(x1, y0), ll(x1, y1), ll(x0, y1)]
    return {"id": oid, "points": pts, **kw}


def line(oid: str, pts: list[tuple[float, float]], **kw: Any) -> dict[str, Any]:
    """Return a line obstacle dict."""
    return {"id": oid, "shape": "line", "points": [ll(*p) for p in pts], **kw}


def poly(pid: str, pts: list[tuple[float, float]], **kw: Any) -> dict[str, Any]:
    """Return a polygon dict (hazards, geofence)."""
    return {"id": pid, "points": [ll(*p) for p in pts], **kw}


def mission(routes: list[dict[str, Any]], **kw: Any) -> Mission:
    """Return a validated mission at ORIGIN."""
    return Mission.model_validate(
        {"origin": {"lat": ORIGIN[0], "lon": ORIGIN[1]}, "routes": routes, **kw}
    )


# The blocked-route scenario the simulator's and the campaigns' tests share: a 200 m primary
# route east, a fence across it at x = 100 m that only the world has (the mission's map does
# not), a backup route round it to the south, and two mapped buildings either side of the fence.
FENCE_WORLD = {
    "obstacles": [line("fence", [(100, -30), (100, 30)], kind="fence", width_m=0.1, height_m=1.5)]
}
GAP_BUILDINGS = [
    box("house-n", 90, 30, 110, 50, kind="building", height_m=6),
    box("house-s", 90, -50, 110, -30, kind="building", height_m=6),
]
PRIMARY = route("primary", [(0, 0), (200, 0)])
BACKUP = route("backup", [(0, 0), (50, -80), (150, -80), (200, 0)])
