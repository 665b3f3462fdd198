"""Helpers that drive the editor the way a user does: keys, clicks on the map, the tabs."""

from __future__ import annotations

from typing import Any


def map_box(page: Any) -> dict[str, float]:
    box: dict[str, float] = page.locator("#map").bounding_box()
    return box


def click_map(page: Any, dx: float, dy: float) -> None:
    """Click the map at (dx, dy) pixels from its top-left corner."""
    box = map_box(page)
    page.mouse.click(box["x"] + dx, box["y"] + dy)


def waypoints(page: Any, route: int = 0) -> list[dict[str, Any]]:
    """The waypoints of a route in the editor's current mission."""
    result: list[dict[str, Any]] = page.evaluate(
        "r => window.weedApp.history.mission.routes[r]?.waypoints ?? []", route
    )
    return result


def wait_saved(page: Any) -> None:
    """Wait until the top bar says the mission is saved (no unsaved changes)."""
    page.wait_for_function(
        "() => /^rev \\d+$/.test(document.getElementById('save-state').textContent)"
    )


def rendered(page: Any) -> None:
    """Wait until the page has drawn what the last edit changed (two animation frames).

    The waypoint table redraws in the next frame after an edit; typing into a cell before that
    frame types into the input the redraw then replaces (on a loaded machine, the next fill came
    first and its value was lost).
    """
    page.evaluate("() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")


def new_mission(page: Any, name: str) -> None:
    page.click("#btn-new")
    page.fill("#mission-name", name)
    page.press("#mission-name", "Enter")
    page.locator("#map").click(position={"x": 5, "y": 400})  # leave the text field


def open_mission(page: Any, mission_id: str) -> None:
    """Open a stored mission by its URL; wait until it is the editor's mission.

    The page is ready before the mission in the link has loaded: an edit made before that
    would be replaced by the loaded mission.
    """
    page.goto(page.url.split("#")[0] + f"#mission={mission_id}")
    page.reload()
    page.wait_for_selector("body.ready")
    page.wait_for_function("id => window.weedApp.ui.missionId === id", arg=mission_id)


def store_and_open(page: Any, api: Any, mission: dict[str, Any]) -> str:
    """Store a mission over HTTP (``api``: an httpx client of the server) and open it; its id."""
    created = api.post("/api/missions", json=mission)
    assert created.status_code == 201, created.text
    mission_id: str = created.json()["id"]
    open_mission(page, mission_id)
    return mission_id


def waypoint_px(page: Any, i: int, route: int = 0) -> tuple[float, float]:
    """The page coordinates of waypoint ``i`` of ``route`` on the map (to click or drag it)."""
    point = page.evaluate(
        """([r, i]) => { const app = window.weedApp;
                 const wp = app.history.mission.routes[r].waypoints[i];
                 const p = app.map.latLngToContainerPoint([wp.lat, wp.lon]);
                 return [p.x, p.y]; }""",
        [route, i],
    )
    box = map_box(page)
    return box["x"] + point[0], box["y"] + point[1]
