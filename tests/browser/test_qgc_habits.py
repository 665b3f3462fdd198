"""What a QGroundControl or Mission Planner user reaches for (issue 21, item 13), in Chromium:
the right-click menu, measuring, several waypoints at once, legs in the table, the budget on
screen, the leg from home, imperial units."""

from __future__ import annotations

from typing import Any

import httpx

from .conftest import small_mission
from .helpers import click_map, map_box, store_and_open, waypoint_px, waypoints


def _spread(name: str, n: int = 5) -> dict[str, Any]:
    """n waypoints 40 m apart eastwards, from 20 m north of home."""
    mission = small_mission(name, n)
    for k, wp in enumerate(mission["routes"][0]["waypoints"]):
        wp["lat"], wp["lon"] = 51.18018, -2.03 + 0.000575 * k
    return mission


def test_right_click_menu_inserts_sets_home_starts_a_route_and_deletes(
    page: Any, api: httpx.Client
) -> None:
    store_and_open(page, api, _spread("menu", 3))
    a, b = waypoint_px(page, 0, 0), waypoint_px(page, 1, 0)
    page.mouse.click((a[0] + b[0]) / 2, (a[1] + b[1]) / 2, button="right")  # on leg 1-2
    menu = page.locator("#context-menu")
    menu.locator("[data-action=insert]").click()
    assert len(waypoints(page)) == 4
    assert menu.is_hidden()
    # Set home on open map.
    box = map_box(page)
    page.mouse.click(box["x"] + 200, box["y"] + 600, button="right")
    menu.locator("[data-action=home]").click()
    origin = page.evaluate("window.weedApp.history.mission.origin")
    assert abs(origin["lat"] - 51.18) > 1e-5
    # Start a new route there, then delete a waypoint from its own menu.
    page.mouse.click(box["x"] + 300, box["y"] + 600, button="right")
    menu.locator("[data-action=new-route]").click()
    assert page.evaluate("window.weedApp.ui.active") == 1
    assert len(waypoints(page, 1)) == 1
    x, y = waypoint_px(page, 3, 0)
    page.mouse.click(x, y, button="right")
    assert "waypoint 4" in menu.inner_text()
    menu.locator("[data-action=delete]").click()
    assert len(waypoints(page, 0)) == 3
    page.keyboard.press("Control+z")
    assert len(waypoints(page, 0)) == 4


def test_measure_tool_shows_distance_and_bearing(page: Any, api: httpx.Client) -> None:
    store_and_open(page, api, _spread("measure", 3))
    page.keyboard.press("m")
    a, b = waypoint_px(page, 0, 0), waypoint_px(page, 2, 0)  # 80 m due east
    page.mouse.click(*a)
    page.mouse.move(b[0], b[1], steps=4)
    page.mouse.click(*b)
    label = page.locator(".measure-label").inner_text()
    metres, bearing = label.split(" · ")
    assert 78 <= float(metres.removesuffix(" m")) <= 82, label
    assert bearing in ("089°", "090°", "091°"), label
    assert len(waypoints(page)) == 3  # measuring adds nothing
    page.keyboard.press("Escape")
    assert page.locator(".measure-label").count() == 0


def test_several_waypoints_move_and_go_together_as_one_edit(page: Any, api: httpx.Client) -> None:
    store_and_open(page, api, _spread("several", 5))
    before = waypoints(page)
    # Shift+drag a box around waypoints 2 and 3.
    (x1, y1), (x2, y2) = waypoint_px(page, 1, 0), waypoint_px(page, 2, 0)
    page.keyboard.down("Shift")
    page.mouse.move(x1 - 15, y1 - 15)
    page.mouse.down()
    page.mouse.move(x2 + 15, y2 + 15, steps=5)
    page.mouse.up()
    page.keyboard.up("Shift")
    assert page.evaluate("window.weedApp.selection.indices") == [1, 2]
    # Shift+click adds the fourth.
    x4, y4 = waypoint_px(page, 3, 0)
    page.keyboard.down("Shift")
    page.mouse.click(x4, y4)
    page.keyboard.up("Shift")
    assert page.evaluate("window.weedApp.selection.indices") == [1, 2, 3]
    # Dragging one moves all three by the same offset, in one undo step.
    page.mouse.move(x1, y1)
    page.mouse.down()
    page.mouse.move(x1, y1 + 60, steps=6)
    page.mouse.up()
    after = waypoints(page)
    d_lat = [after[k]["lat"] - before[k]["lat"] for k in range(5)]
    assert d_lat[0] == 0 and d_lat[4] == 0
    assert d_lat[1] < 0 and abs(d_lat[2] - d_lat[1]) < 1e-12 and abs(d_lat[3] - d_lat[1]) < 1e-12
    page.keyboard.press("Control+z")
    assert waypoints(page) == before
    page.keyboard.press("Control+Shift+z")
    page.keyboard.press("Delete")
    assert [w["lon"] for w in waypoints(page)] == [before[0]["lon"], before[4]["lon"]]
    page.keyboard.press("Control+z")
    assert len(waypoints(page)) == 5


def test_table_legs_budget_chip_home_leg_and_imperial_units(page: Any, api: httpx.Client) -> None:
    mission = _spread("legs", 3)
    mission["settings"] = {"time_budget_s": 600}
    store_and_open(page, api, mission)
    page.keyboard.press("2")
    first = page.locator(".wp-row[data-index='0'] .c-leg").inner_text().split("\n")
    second = page.locator(".wp-row[data-index='1'] .c-leg").inner_text().split("\n")
    assert first[0] == "20 m 000°", first  # from home, due north
    assert second[0] == "40 m 090°", second
    assert second[1].count(":") == 1  # its drive time, m:ss
    # The leg from home is drawn.
    leg = page.evaluate("window.weedApp.homeLeg.latlngs()")
    assert leg == [[51.18, -2.03], [51.18018, -2.03]]
    # The estimate against the budget is on screen whatever the tab, red when over.
    chip = page.locator("#budget-chip")
    assert chip.is_visible() and "/ 10:00" in chip.inner_text()
    assert "over" not in (chip.get_attribute("class") or "")
    page.keyboard.press("1")
    budget = page.locator("#mission-settings .field", has_text="time budget").locator("input")
    budget.fill("0.5")
    budget.press("Enter")
    page.wait_for_function(
        "() => document.getElementById('budget-chip').textContent.includes('/ 0:30')"
    )
    assert "over" in (chip.get_attribute("class") or "")
    # Imperial units: display only.
    page.locator(".legend-check", has_text="Imperial units").locator("input").check()
    page.click("[data-tab=waypoints]")
    second = page.locator(".wp-row[data-index='1'] .c-leg").inner_text().split("\n")
    assert second[0] == "131 ft 090°", second
    assert "ft" in page.inner_text(".leaflet-control-scale")
    stored = page.evaluate("window.weedApp.history.mission.routes[0].waypoints[1].lat")
    assert stored == 51.18018
    page.locator(".legend-check", has_text="Imperial units").locator("input").uncheck()
    # The table redraws in the next frame: wait for it rather than read before it.
    page.wait_for_function(
        "() => document.querySelector(\".wp-row[data-index='1'] .c-leg\")"
        ".textContent.startsWith('40 m')"
    )
    click_map(page, 5, 400)
