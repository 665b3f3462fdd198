"""Small missions for the API tests, as native JSON."""

from __future__ import annotations

import copy
from typing import Any

import httpx

ORIGIN = {"lat": 51.18, "lon": -2.03}


def small_mission(name: str = "api test", n: int = 3, step_deg: float = 0.0001) -> dict[str, Any]:
    """A short mission: one route of ``n`` waypoints heading east from the origin."""
    return {
        "format": "weed-mission",
        "version": 1,
        "name": name,
        "origin": dict(ORIGIN),
        "routes": [
            {
                "id": "primary",
                "name": "primary",
                "waypoints": [
                    {"lat": ORIGIN["lat"], "lon": ORIGIN["lon"] + i * step_deg} for i in range(n)
                ],
            }
        ],
        "settings": {"time_budget_s": 600},
    }


def with_waypoint_lat(mission: dict[str, Any], index: int, lat: Any) -> dict[str, Any]:
    """A copy with one waypoint's latitude replaced."""
    m = copy.deepcopy(mission)
    m["routes"][0]["waypoints"][index]["lat"] = lat
    return m


def create(c: httpx.Client, mission: dict[str, Any]) -> str:
    """Store a mission over HTTP; its id."""
    r = c.post("/api/missions", json=mission)
    assert r.status_code == 201, r.text
    ident: str = r.json()["id"]
    return ident
