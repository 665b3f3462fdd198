"""Small things the screen got wrong (issue 21, item 12), each seen in a real Chromium."""

from __future__ import annotations

import json
import uuid
from pathlib import Path
from typing import Any

import httpx
from tilepack_util import make_mbtiles

from .conftest import small_mission
from .helpers import store_and_open, waypoints

RUN_TIMEOUT_S = 120.0


def _box(page: Any, selector: str) -> dict[str, float]:
    box: dict[str, float] = page.locator(selector).first.bounding_box()
    assert box is not None, selector
    return box


def _overlap(a: dict[str, float], b: dict[str, float]) -> bool:
    return (
        a["x"] < b["x"] + b["width"]
        and b["x"] < a["x"] + a["width"]
        and a["y"] < b["y"] + b["height"]
        and b["y"] < a["y"] + a["height"]
    )


def test_run_result_names_routes_as_the_user_named_them(page: Any, api: httpx.Client) -> None:
    mission = small_mission("named routes", 3)
    mission["routes"][0]["name"] = "Main road"
    mission["settings"] = {"perfect_sensing": True, "time_budget_s": 600}
    store_and_open(page, api, mission)
    page.keyboard.press("4")
    page.click("#btn-run")
    page.wait_for_function(
        "() => document.querySelector('#run-summary table') !== null",
        timeout=RUN_TIMEOUT_S * 1000,
    )
    row = page.locator("#run-summary tr", has_text="waypoints reached")
    assert "Main road (primary): 3" in row.inner_text()


def test_origin_latitude_shows_seven_decimals_not_seventeen(page: Any, api: httpx.Client) -> None:
    mission = small_mission("long origin", 2)
    mission["origin"] = {"lat": 51.17971234567891, "lon": -2.0312345678912345}
    store_and_open(page, api, mission)
    lat = page.locator("#mission-settings .field", has_text="origin lat").locator("input")
    lon = page.locator("#mission-settings .field", has_text="origin lon").locator("input")
    assert lat.input_value() == "51.1797123"
    assert lon.input_value() == "-2.0312346"
    # Editing another setting keeps the stored origin's full precision.
    stored = page.evaluate("window.weedApp.history.mission.origin.lat")
    assert stored == 51.17971234567891


def test_checks_tab_label_stays_on_one_line_with_its_badge(page: Any) -> None:
    tab = page.locator("[data-tab=checks]")
    plain = tab.bounding_box()["height"]
    page.evaluate(
        "() => { const b = document.getElementById('checks-badge');"
        " b.textContent = '128'; b.className = 'badge bad'; }"
    )
    assert tab.bounding_box()["height"] == plain  # no second line
    label = _box(page, "[data-tab=checks]")
    badge = _box(page, "#checks-badge")
    assert badge["x"] + badge["width"] <= label["x"] + label["width"] + 0.5


def _small_window(browser: Any, base_url: str) -> Any:
    context = browser.new_context(viewport={"width": 1024, "height": 700})
    small = context.new_page()
    small.goto(base_url + "/")
    small.wait_for_selector("body.ready")
    return small


def test_the_toolbar_stays_on_the_map_on_a_small_window(browser: Any, base_url: str) -> None:
    """At 1024 px the drawing toolbar ran over the panel and hid its first three tabs."""
    page = _small_window(browser, base_url)
    try:
        bar, wrap = _box(page, "#toolbar"), _box(page, "#map-wrap")
        assert bar["x"] + bar["width"] <= wrap["x"] + wrap["width"], (bar, wrap)
        for tab in ("mission", "waypoints", "checks"):
            assert not _overlap(bar, _box(page, f"[data-tab={tab}]")), tab
        # wrapped to two rows, it pushes the place search down instead of covering it
        assert not _overlap(bar, _box(page, ".placesearch"))
        page.click("[data-tab=checks]")  # reachable by the mouse
        assert page.locator("[data-tab=checks][aria-selected=true]").count() == 1
        page.set_viewport_size({"width": 1400, "height": 700})  # one row again: back up
        page.wait_for_function(
            "() => document.querySelector('.placesearch').style.marginTop === ''"
        )
    finally:
        page.context.close()


def test_hints_and_toasts_never_cover_the_legend_on_a_small_window(
    browser: Any, base_url: str
) -> None:
    page = _small_window(browser, base_url)
    try:
        controls = [_box(page, s) for s in (".legend", ".basemap", ".leaflet-control-scale")]
        for key in "valongthju":
            page.keyboard.press(key)
            hint = _box(page, "#mode-hint")
            assert hint["width"] > 0
            for other in controls:
                assert not _overlap(hint, other), (key, hint, other)
            page.keyboard.press("Escape")
        page.keyboard.press("b")  # "Backup route added: click the map ..." as a toast
        toast = _box(page, ".toast")
        for other in [*controls, _box(page, "#mode-hint")]:
            assert not _overlap(toast, other), (toast, other)
    finally:
        page.context.close()


def test_legend_imagery_box_is_checked_while_a_pack_is_drawn(
    page: Any, api: httpx.Client, tmp_path: Path
) -> None:
    path = tmp_path / f"legend-{uuid.uuid4().hex[:6]}.mbtiles"
    make_mbtiles(path, (30, 120, 30))
    made = api.post("/api/tiles", files={"file": (path.name, path.read_bytes())})
    assert made.status_code == 201, made.text
    name = made.json()["name"]
    page.reload()
    page.wait_for_selector("body.ready")
    page.select_option("#basemap-select", name)
    box = page.locator(".legend-tiles input[type=checkbox]")
    assert box.is_checked() and box.is_enabled()
    box.uncheck()  # hides the imagery: the grid alone
    assert page.input_value("#basemap-select") == ""
    assert page.evaluate("window.weedApp.basemap.layer") is None
    box.check()  # brings the pack back
    assert page.input_value("#basemap-select") == name
    page.select_option("#basemap-select", "")
    api.delete(f"/api/tiles/{name}")


def test_text_typed_as_a_latitude_does_not_stay_in_the_cell(page: Any, api: httpx.Client) -> None:
    store_and_open(page, api, small_mission("typed abc", 2))
    page.keyboard.press("2")
    cell = page.locator(".wp-row[data-index='1'] .c-lat")
    before = waypoints(page)[1]["lat"]
    cell.fill("abc")
    cell.press("Enter")
    assert waypoints(page)[1]["lat"] == before
    assert cell.input_value() == f"{before:.7f}"
    assert "latitude" in (cell.get_attribute("title") or "")
    assert "invalid" in (cell.get_attribute("class") or "")


def test_campaign_on_a_mission_with_a_checks_error_asks_first(page: Any, api: httpx.Client) -> None:
    mission = small_mission("campaign into no-go", 3)
    wps = mission["routes"][0]["waypoints"]
    lat, lon = wps[1]["lat"], wps[1]["lon"]
    d = 0.00005
    mission["nogo"] = [
        {
            "id": "pond",
            "name": "Pond",
            "points": [
                {"lat": lat - d, "lon": lon - d},
                {"lat": lat - d, "lon": lon + d},
                {"lat": lat + d, "lon": lon + d},
                {"lat": lat + d, "lon": lon - d},
            ],
        }
    ]
    mission_id = store_and_open(page, api, mission)
    page.keyboard.press("6")
    asked: list[str] = []

    def dismiss(dialog: Any) -> None:
        asked.append(dialog.message)
        dialog.dismiss()

    page.on("dialog", dismiss)
    page.fill("#campaign-runs-count", "3")
    page.click("#btn-campaign-start")
    for _ in range(100):  # the click waits for the pending checks, then asks
        if asked:
            break
        page.wait_for_timeout(100)
    assert asked and "error" in asked[0] and "Pond" in asked[0], asked
    page.wait_for_timeout(500)
    assert api.get(f"/api/missions/{mission_id}/campaigns").json() == []


FINALE = Path(__file__).resolve().parents[2] / "missions" / "mod-finale.mission.json"
CUT_CELLS = """() => {
    const cut = (e) => e.scrollWidth > e.clientWidth;
    const rows = [...document.querySelectorAll(".wp-row:not(.wp-head)")];
    return {
      inputs: rows.flatMap((r) => [...r.querySelectorAll("input.c-lat, input.c-lon")])
        .filter(cut).map((e) => e.value),
      legs: rows.map((r) => r.querySelector(".c-leg")).filter(cut).map((e) => e.textContent),
      heads: [...document.querySelectorAll(".wp-head > span")].filter(cut)
        .map((e) => e.textContent),
    };
  }"""


def test_waypoint_table_shows_whole_coordinates_and_legs(page: Any, api: httpx.Client) -> None:
    """Every column shrank alike to fit the panel: 51.1708989 read "51.17089", legs were cut."""
    store_and_open(page, api, json.loads(FINALE.read_text()))
    page.keyboard.press("2")
    page.locator(".wp-row:not(.wp-head) input.c-lat").first.wait_for()
    assert page.evaluate(CUT_CELLS) == {"inputs": [], "legs": [], "heads": []}


def test_shortcuts_work_after_a_click_on_a_legend_checkbox(page: Any, api: httpx.Client) -> None:
    """A checkbox with the focus took every shortcut for typing: tabs, tools and Ctrl+Z died."""
    store_and_open(page, api, small_mission(f"keys {uuid.uuid4().hex[:6]}", 3))
    page.get_by_label("Imperial units").check()
    page.keyboard.press("2")
    assert page.locator("[data-tab=waypoints][aria-selected=true]").count() == 1
    before = waypoints(page)
    page.keyboard.press("Delete")  # nothing selected: nothing goes
    page.locator(".wp-row:not(.wp-head)").nth(1).locator(".c-i").click()
    page.get_by_label("Imperial units").uncheck()  # the focus back on the checkbox
    page.keyboard.press("Delete")
    assert len(waypoints(page)) == len(before) - 1
    page.keyboard.press("Control+z")
    assert waypoints(page) == before
