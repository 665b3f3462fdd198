"""The route under edit stays the one the user chose (issue 21, item 9), in a real Chromium."""

from __future__ import annotations

from typing import Any

from .helpers import click_map, new_mission, waypoint_px, waypoints


def test_clicks_for_a_backup_on_a_primary_waypoint_add_to_the_backup(page: Any) -> None:
    new_mission(page, "backup through a primary point")
    page.keyboard.press("a")
    click_map(page, 250, 300)
    click_map(page, 450, 300)
    page.keyboard.press("b")  # a backup route, under edit, tool still "add"
    click_map(page, 250, 500)
    x, y = waypoint_px(page, 1, 0)  # right on the primary's second waypoint
    page.mouse.click(x, y)
    click_map(page, 600, 500)  # and on, in open map
    assert page.evaluate("window.weedApp.ui.active") == 1
    assert len(waypoints(page, 0)) == 2, "the primary got nothing"
    backup = waypoints(page, 1)
    assert len(backup) == 3
    primary_wp = waypoints(page, 0)[1]
    assert (backup[1]["lat"], backup[1]["lon"]) == (primary_wp["lat"], primary_wp["lon"])


def test_selecting_another_routes_waypoint_says_the_route_changed(page: Any) -> None:
    new_mission(page, "switch by click")
    page.keyboard.press("a")
    click_map(page, 250, 300)
    click_map(page, 450, 300)
    page.keyboard.press("b")
    click_map(page, 250, 500)
    page.keyboard.press("v")
    x, y = waypoint_px(page, 0, 0)
    page.mouse.click(x, y)
    assert page.evaluate("window.weedApp.ui.active") == 0
    page.locator(".toast", has_text="Now editing Primary").wait_for()
