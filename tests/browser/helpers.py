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
