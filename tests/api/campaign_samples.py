"""Small missions and helpers for the campaign API, browser tests and the campaign bench."""

from __future__ import annotations

from typing import Any

import httpx

from weed_core.geo import LocalFrame

# A server for campaigns: no example missions, one worker for runs and two for campaign runs
# (a module's `campaign_env` fixture adds its limits).
CAMPAIGN_ENV = {"WEED_LOAD_EXAMPLES": "false", "WEED_WORKERS": "1", "WEED_CAMPAIGN_WORKERS": "2"}

ORIGIN = (51.18, -2.03)
FRAME = LocalFrame(*ORIGIN)


def ll(x_m: float, y_m: float) -> dict[str, float]:
    """A lat/lon dict of a point in local metres (x east, y north) from ORIGIN."""
    lat, lon = FRAME.to_geodetic(x_m, y_m)
    return {"lat": lat, "lon": lon}


def open_mission(name: str = "campaign open", length_m: float = 12.0) -> dict[str, Any]:
    """A short straight route on open ground: every run completes."""
    return {
        "format": "weed-mission",
        "version": 1,
        "name": name,
        "origin": {"lat": ORIGIN[0], "lon": ORIGIN[1]},
        "routes": [{"id": "primary", "waypoints": [ll(0, 0), ll(length_m, 0)]}],
        "settings": {"time_budget_s": 600},
    }


WALL_X_M = 20.0


def walled_mission(name: str = "campaign walled") -> dict[str, Any]:
    """A route through an unknown wall at x = 20 m with no backup: every run fails blocked.

    Sonar off, so nothing turns the robot away: it stops at the wall and its progress timeout
    (20 s) ends the run where it stands.
    """
    m = open_mission(name)
    m["routes"] = [{"id": "primary", "waypoints": [ll(0, 0), ll(40, 0)]}]
    wall = [ll(WALL_X_M, -10), ll(WALL_X_M + 1, -10), ll(WALL_X_M + 1, 10), ll(WALL_X_M, 10)]
    m["world"] = {"obstacles": [{"id": "wall", "kind": "wall", "points": wall}]}
    m["settings"] = {
        "time_budget_s": 600,
        "progress": {"time_allowance_s": 20},
        "robot": {"sonar": {"count": 0}},
    }
    return m


def start_campaign(
    c: httpx.Client,
    mission_id: str,
    runs: int,
    seed: int | None = None,
    vary: list[str] | None = None,
) -> str:
    """Start a campaign of a stored mission (the server's default seed when None); its id."""
    body: dict[str, Any] = {"runs": runs}
    if seed is not None:
        body["seed"] = seed
    if vary is not None:
        body["vary"] = vary
    r = c.post(f"/api/missions/{mission_id}/campaigns", json=body)
    assert r.status_code == 202, r.text
    ident: str = r.json()["id"]
    return ident
