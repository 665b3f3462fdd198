"""Editing a mission on the map in a real Chromium: click, drag, insert, undo, save, reload."""

from __future__ import annotations

import uuid
from typing import Any

import httpx

from .conftest import small_mission
from .helpers import (
    click_map,
    map_box,
    new_mission,
    open_mission,
    rendered,
    wait_saved,
    waypoint_px,
    waypoints,
)


def test_build_mission_by_clicking_then_save_reload_and_find_it(
    page: Any, api: httpx.Client
) -> None:
    name = f"clicked {uuid.uuid4().hex[:6]}"
    new_mission(page, name)
    page.keyboard.press("a")
    for dx, dy in [(300, 300), (450, 320), (600, 420)]:
        click_map(page, dx, dy)
    assert len(waypoints(page)) == 3
    page.keyboard.press("2")
    assert page.locator(".wp-row:not(.wp-head)").count() == 3
    page.keyboard.press("Control+s")
    wait_saved(page)
    mission_id = page.evaluate("window.weedApp.ui.missionId")
    stored = api.get(f"/api/missions/{mission_id}").json()
    assert stored["mission"]["name"] == name
    assert len(stored["mission"]["routes"][0]["waypoints"]) == 3

    page.reload()
    page.wait_for_selector("body.ready")
    assert page.input_value("#mission-name") == name
    assert len(waypoints(page)) == 3
    page.click("#btn-new")
    page.click("[data-tab=files]")
    link = page.locator("#mission-list a", has_text=name)
    link.wait_for()
    link.click()
    page.wait_for_function(f"() => document.getElementById('mission-name').value === {name!r}")
    assert [round(w["lat"], 7) for w in waypoints(page)] == [
        round(w["lat"], 7) for w in stored["mission"]["routes"][0]["waypoints"]
    ]


def test_drag_a_waypoint_then_undo_and_redo_with_the_keyboard(page: Any) -> None:
    new_mission(page, "drag and undo")
    page.keyboard.press("a")
    click_map(page, 300, 300)
    click_map(page, 500, 300)
    page.keyboard.press("v")
    before = waypoints(page)[1]
    x, y = waypoint_px(page, 1)
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x + 40, y + 60, steps=6)
    page.mouse.up()
    moved = waypoints(page)[1]
    assert moved["lat"] < before["lat"]  # dragged down the screen: south
    assert moved["lon"] > before["lon"]  # and right: east
    assert len(waypoints(page)) == 2  # a drag adds nothing

    page.keyboard.press("Control+z")
    assert waypoints(page)[1] == before
    page.keyboard.press("Control+Shift+z")
    assert waypoints(page)[1] == moved
    page.keyboard.press("Control+z")
    page.keyboard.press("Control+y")
    assert waypoints(page)[1] == moved
    page.keyboard.press("Control+z")
    page.keyboard.press("Control+z")
    assert len(waypoints(page)) == 1  # undo walks back through the adds too
    page.click("#btn-redo")
    assert len(waypoints(page)) == 2


def test_click_on_a_leg_inserts_between_and_delete_removes(page: Any) -> None:
    new_mission(page, "insert")
    page.keyboard.press("a")
    click_map(page, 300, 300)
    click_map(page, 600, 300)
    first, last = waypoints(page)
    click_map(page, 450, 300)  # on the leg
    wps = waypoints(page)
    assert len(wps) == 3
    assert wps[0] == first and wps[2] == last
    assert first["lon"] < wps[1]["lon"] < last["lon"]
    assert page.evaluate("window.weedApp.ui.selected.i") == 1
    page.keyboard.press("Delete")
    assert waypoints(page) == [first, last]


def test_table_edits_coordinates_heading_and_scan(page: Any) -> None:
    new_mission(page, "table")
    page.keyboard.press("a")
    click_map(page, 300, 300)
    click_map(page, 500, 350)
    page.keyboard.press("2")
    row = page.locator(".wp-row[data-index='1']")
    row.locator(".c-lat").fill("51.1812345")
    row.locator(".c-lat").press("Enter")
    assert waypoints(page)[1]["lat"] == 51.1812345
    rendered(page)
    row = page.locator(".wp-row[data-index='1']")
    row.locator(".c-head").fill("hold 90")
    row.locator(".c-head").press("Enter")
    assert waypoints(page)[1]["heading"] == {"mode": "hold", "heading_deg": 90}
    rendered(page)
    row = page.locator(".wp-row[data-index='1']")
    row.locator(".c-scan").fill("180")
    row.locator(".c-scan").press("Enter")
    assert waypoints(page)[1]["scan"]["sweep_deg"] == 180
    rendered(page)
    row = page.locator(".wp-row[data-index='1']")
    row.locator(".c-head").fill("sideways")
    row.locator(".c-head").press("Enter")
    assert "invalid" in (row.locator(".c-head").get_attribute("class") or "")
    assert waypoints(page)[1]["heading"]["mode"] == "hold"  # a bad entry changes nothing
    page.locator(".wp-row[data-index='1'] button[title='move up']").click()
    assert waypoints(page)[0]["lat"] == 51.1812345


def test_backup_route_and_drawn_obstacle_and_world_target(page: Any) -> None:
    new_mission(page, "shapes")
    page.keyboard.press("a")
    click_map(page, 200, 300)
    click_map(page, 400, 300)
    page.keyboard.press("b")  # add a backup route, tool stays "add"
    click_map(page, 200, 500)
    click_map(page, 400, 500)
    routes = page.evaluate("window.weedApp.history.mission.routes.map(r => r.waypoints.length)")
    assert routes == [2, 2]
    assert page.locator(".legend-row").count() == 2

    page.keyboard.press("o")
    for dx, dy in [(600, 200), (700, 200), (700, 300)]:
        click_map(page, dx, dy)
    click_map(page, 600, 200)  # back on the first corner closes the polygon
    obstacles = page.evaluate("window.weedApp.history.mission.obstacles")
    assert len(obstacles) == 1 and len(obstacles[0]["points"]) == 3

    page.keyboard.press("t")
    click_map(page, 650, 500)
    targets = page.evaluate("window.weedApp.history.mission.world.targets")
    assert len(targets) == 1
    page.keyboard.press("w")  # hide the world layer
    assert page.locator(".target-icon").count() == 0
    page.keyboard.press("w")
    assert page.locator(".target-icon").count() == 1


def test_server_checks_show_problems_in_the_checks_tab(page: Any) -> None:
    new_mission(page, "checks")
    page.keyboard.press("a")
    click_map(page, 300, 300)
    page.locator("#mission-settings input").first.fill("0")
    page.locator("#mission-settings input").first.press("Enter")
    page.keyboard.press("3")
    problem = page.locator("#check-list .issue.problem", has_text="time_budget_s")
    problem.wait_for()  # the debounced server check answers after the edit
    assert "settings" in problem.inner_text()
    assert page.inner_text("#checks-badge") != ""


def test_line_obstacle_with_width_and_its_popup_and_shape_edit(page: Any) -> None:
    new_mission(page, "line and popup")
    page.keyboard.press("l")
    click_map(page, 300, 200)
    click_map(page, 300, 400)
    box = map_box(page)
    page.mouse.dblclick(box["x"] + 450, box["y"] + 400)  # double-click finishes the line
    obstacles = page.evaluate("window.weedApp.history.mission.obstacles")
    assert len(obstacles) == 1
    line = obstacles[0]
    assert line["shape"] == "line" and line["kind"] == "fence" and len(line["points"]) >= 3

    page.keyboard.press("v")
    click_map(page, 300, 300)  # on the line: its popup
    form = page.locator(".leaflet-popup .item-form")
    form.wait_for()
    form.locator("label", has_text="width").locator("input").fill("2.5")
    form.locator("label", has_text="width").locator("input").press("Enter")
    assert page.evaluate("window.weedApp.history.mission.obstacles[0].width_m") == 2.5
    form = page.locator(".leaflet-popup .item-form")
    form.locator("select").select_option("wall")
    assert page.evaluate("window.weedApp.history.mission.obstacles[0].kind") == "wall"

    page.locator(".leaflet-popup .item-form button", has_text="Edit shape").click()
    page.locator(".leaflet-popup").wait_for(state="detached")  # it fades out over the line
    vertex = page.locator(".marker-icon").first  # Geoman's vertex handles
    vertex.wait_for()
    handle = vertex.bounding_box()
    page.mouse.move(handle["x"] + handle["width"] / 2, handle["y"] + handle["height"] / 2)
    page.mouse.down()
    for step in range(1, 7):  # Leaflet moves a dragged marker once per frame: give it frames
        page.mouse.move(handle["x"] + 10 * step, handle["y"] + 2 * step)
        page.wait_for_timeout(40)
    page.evaluate("() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")
    page.mouse.up()
    reshaped = page.evaluate("window.weedApp.history.mission.obstacles[0].points")
    assert reshaped[0] != line["points"][0] and reshaped[1:] == line["points"][1:]
    page.keyboard.press("Escape")
    page.keyboard.press("Control+z")
    assert page.evaluate("window.weedApp.history.mission.obstacles[0].points") == line["points"]


def test_planner_warnings_appear_on_the_map_and_in_the_list(page: Any, api: httpx.Client) -> None:
    mission = small_mission("close points", 3)
    wps = mission["routes"][0]["waypoints"]
    wps.insert(2, {"lat": wps[1]["lat"] + 0.00001, "lon": wps[1]["lon"]})  # 1.1 m from the last
    created = api.post("/api/missions", json=mission).json()
    assert created["checks"]["warnings"], "the service should warn about the close waypoints"
    open_mission(page, created["id"])
    page.keyboard.press("3")
    warning = page.locator("#check-list .issue.warning", has_text="waypoint 3")
    warning.first.wait_for()
    assert "GPS" in warning.first.inner_text()
    assert page.evaluate("window.weedApp.checks.layer.getLayers().length") >= 1  # ring on the map
    page.keyboard.press("f")
    point = page.evaluate(
        """w => { const p = window.weedApp.map.latLngToContainerPoint([w.lat, w.lon]);
                 return [p.x, p.y]; }""",
        wps[2],
    )
    box = map_box(page)
    page.mouse.move(box["x"] + point[0], box["y"] + point[1])
    tooltip = page.locator(".leaflet-tooltip", has_text="⚠")
    tooltip.wait_for()
    assert "GPS" in tooltip.inner_text()
    page.keyboard.press("Control+z")  # nothing to undo after loading: nothing changes
    warning.first.click()
    centre = page.evaluate(
        "(() => { const c = window.weedApp.map.getCenter(); return [c.lat, c.lng]; })()"
    )
    assert abs(centre[0] - wps[2]["lat"]) < 1e-4 and abs(centre[1] - wps[2]["lon"]) < 1e-4
    # Moving the point away clears the warning after the debounced re-check.
    page.keyboard.press("2")
    row = page.locator(".wp-row[data-index='2']")
    row.locator(".c-lat").fill(str(wps[1]["lat"] + 0.0002))
    row.locator(".c-lat").press("Enter")
    page.keyboard.press("3")
    warning.first.wait_for(state="detached")


def test_unsaved_edits_survive_a_reload_as_a_draft(page: Any) -> None:
    new_mission(page, "draft")
    page.keyboard.press("a")
    click_map(page, 300, 300)
    click_map(page, 400, 300)
    before = waypoints(page)
    page.wait_for_function("() => localStorage.getItem('weed.draft') !== null")
    page.reload()
    page.wait_for_selector("body.ready")
    assert waypoints(page) == []
    page.locator("#banner .draft-msg").wait_for()
    page.click("#btn-draft-restore")
    assert waypoints(page) == before
    assert page.input_value("#mission-name") == "draft"
    page.keyboard.press("Control+s")
    wait_saved(page)
    assert page.evaluate("localStorage.getItem('weed.draft')") is None  # saved: no draft left


def test_the_editor_needs_no_internet(browser: Any, base_url: str) -> None:
    context = browser.new_context()
    pg = context.new_page()
    requested: list[str] = []
    pg.on("request", lambda req: requested.append(req.url))
    pg.goto(base_url + "/")
    pg.wait_for_selector("body.ready")
    pg.keyboard.press("a")
    pg.locator("#map").click(position={"x": 300, "y": 300})
    pg.wait_for_timeout(600)  # the debounced check goes out too
    assert pg.locator("canvas.metric-grid").count() == 1  # the offline base layer
    assert pg.locator(".leaflet-control-scale").count() == 1
    foreign = [url for url in requested if not url.startswith((base_url, "data:", "blob:"))]
    context.close()
    assert foreign == [], f"requests off the server: {foreign}"


def test_a_thousand_waypoints_keep_the_table_small(page: Any) -> None:
    mission = small_mission("thousand", 1000)
    page.evaluate("m => window.weedApp.load(m)", mission)
    page.keyboard.press("2")
    page.wait_for_function("() => document.querySelectorAll('.wp-row[data-index]').length > 0")
    rows = page.locator(".wp-row[data-index]:not([hidden])").count()
    assert 5 < rows < 80  # only the rows in view exist
    page.keyboard.press("]")
    page.evaluate("window.weedApp.select(0, 899, {pan: true})")
    page.locator(".wp-row[data-index='899'].selected").wait_for()
    assert page.evaluate("window.weedApp.routes.views[0].markers.length") == 1000
