"""What a new user reads in the editor: the description, check severities, names and numbers."""

from __future__ import annotations

from typing import Any

import httpx

from tests.api.api_wait import start_run, wait_run

from .conftest import small_mission
from .helpers import open_mission


def _nogo_across(mission: dict[str, Any]) -> dict[str, Any]:
    """A no-go area square on the leg between the first two waypoints."""
    a, b = mission["routes"][0]["waypoints"][:2]
    lat, lon = (a["lat"] + b["lat"]) / 2, (a["lon"] + b["lon"]) / 2
    d = 0.00003
    corners = [(-d, -d), (-d, d), (d, d), (d, -d)]
    points = [{"lat": lat + y, "lon": lon + x} for y, x in corners]
    return {"id": "nogo-1", "name": "pond", "points": points}


def test_the_mission_description_is_shown_and_kept(page: Any, api: httpx.Client) -> None:
    """Item 3: the Mission tab shows the stored description; editing it keeps the rest."""
    mission = small_mission("described", 3)
    text = "Intended outcome: " + "scan both barns, then the crossroads. " * 24
    mission["description"] = text
    created = api.post("/api/missions", json=mission).json()
    open_mission(page, created["id"])
    box = page.locator("#mission-settings textarea")
    assert len(text) > 900
    assert box.input_value() == text
    box.fill(text + " Added line.")
    box.blur()
    assert page.evaluate("window.weedApp.history.mission.description").endswith("Added line.")


def test_a_leg_into_a_nogo_area_is_an_error_and_a_run_asks_first(
    page: Any, api: httpx.Client
) -> None:
    """Item 7: entering a no-go area is an error (red, first) and Run asks before starting."""
    mission = small_mission("into the pond", 3)
    mission["nogo"] = [_nogo_across(mission)]
    mission["routes"].append(
        {"id": "backup-1", "name": "Backup", "waypoints": mission["routes"][0]["waypoints"][1:]}
    )
    mission["routes"][1]["waypoints"][-1] = {"lat": 51.19, "lon": -2.03}  # ends far from the goal
    created = api.post("/api/missions", json=mission).json()
    open_mission(page, created["id"])
    page.keyboard.press("3")
    error = page.locator("#check-list .issue.error", has_text="no-go area 'pond'")
    error.first.wait_for()
    # The error comes before the backup's "ends ... from the goal" warning, and is red.
    kinds = page.eval_on_selector_all("#check-list .issue", "els => els.map(e => e.className)")
    assert "error" in kinds[0] and any("warning" in k for k in kinds[1:])
    colour = error.first.locator(".msg").evaluate("e => getComputedStyle(e).color")
    assert colour == "rgb(198, 40, 40)"
    assert "bad" in page.get_attribute("#checks-badge", "class")
    rings = page.evaluate(
        "window.weedApp.checks.layer.getLayers().map(l => [l.options.color, l.options.dashArray])"
    )
    assert ["#d50000", None] in rings and any(c != "#d50000" for c, _ in rings)
    assert all(c != "#ef6c00" for c, _ in rings)  # never the orange of backup route 1

    # Run asks first: dismissing starts nothing, accepting starts the run.
    page.keyboard.press("4")
    asked: list[str] = []

    def dismiss(dialog: Any) -> None:
        asked.append(dialog.message)
        dialog.dismiss()

    page.once("dialog", dismiss)
    page.click("#btn-run")
    page.wait_for_function("() => true")
    page.wait_for_timeout(500)
    assert asked and "error" in asked[0] and "pond" in asked[0]
    assert api.get(f"/api/missions/{created['id']}/runs").json() == []
    page.once("dialog", lambda d: d.accept())
    page.click("#btn-run")
    page.locator("#run-progress").wait_for()
    page.wait_for_function(
        f"() => fetch('/api/missions/{created['id']}/runs').then(r => r.json())"
        ".then(l => l.length === 1)"
    )


def test_run_with_unsaved_edits_asks_before_saving_a_revision(page: Any, api: httpx.Client) -> None:
    """Item 9: Run with unsaved edits asks before it saves a new revision."""
    created = api.post("/api/missions", json=small_mission("dirty run", 3)).json()
    open_mission(page, created["id"])
    page.fill("#mission-name", "dirty run renamed")
    page.press("#mission-name", "Enter")
    page.locator("#map").click(position={"x": 5, "y": 400})  # leave the text field
    page.keyboard.press("4")
    page.once("dialog", lambda d: d.dismiss())
    page.click("#btn-run")
    page.wait_for_timeout(500)
    assert api.get(f"/api/missions/{created['id']}").json()["mission"]["name"] == "dirty run"
    assert page.evaluate("window.weedApp.history.dirty") is True


def test_a_typed_origin_moves_the_map_and_markers_carry_numbers(
    page: Any, api: httpx.Client
) -> None:
    """Item 5: a new origin brings the map there; a start marker; numbered waypoints."""
    created = api.post("/api/missions", json=small_mission("numbered", 3)).json()
    open_mission(page, created["id"])
    start = page.locator(".start-icon")
    assert start.count() == 1 and "start" in start.inner_text()
    drawn = page.evaluate("window.weedApp.numbers.drawn()")
    assert [n for _, n in drawn] == [1, 2, 3]
    inked = page.evaluate(
        """() => { const c = document.querySelector('canvas.wp-numbers');
                   const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
                   let n = 0; for (let i = 3; i < d.length; i += 4) if (d[i] > 0) n++;
                   return n; }"""
    )
    assert inked > 30  # the digits are really painted
    lat = page.locator("#mission-settings label.field", has_text="origin lat").locator("input")
    lat.fill("52.2")
    lat.press("Enter")
    page.wait_for_function("() => Math.abs(window.weedApp.map.getCenter().lat - 52.2) < 0.01")
    box = start.bounding_box()
    map_box = page.locator("#map").bounding_box()
    assert map_box["x"] < box["x"] < map_box["x"] + map_box["width"]
    assert map_box["y"] < box["y"] < map_box["y"] + map_box["height"]


def test_checks_popups_and_events_use_the_names_and_numbers_the_user_sees(
    page: Any, api: httpx.Client
) -> None:
    """Item 4: one 1-based numbering and user-visible names in checks, popups and run events."""
    mission = small_mission("named", 3)
    route = mission["routes"][0]
    route["id"], route["name"] = "primary-1", "Primary"
    route["waypoints"][0]["scan"] = {"sweep_deg": 90, "rate_deg_s": 30}  # a scan event to read
    barn = _nogo_across(mission)
    mission["obstacles"] = [
        {"id": "obs-1", "name": "barn", "kind": "building", "points": barn["points"]}
    ]
    created = api.post("/api/missions", json=mission).json()
    open_mission(page, created["id"])
    page.keyboard.press("3")
    issue = page.locator("#check-list .issue.error").first
    issue.wait_for()
    text = issue.inner_text()
    # The leg into the barn ends at the table's waypoint 2 of the route named Primary.
    assert "route 'Primary' (primary-1) waypoint 2" in text
    assert "obstacle 'barn' (obs-1)" in text
    assert "routes[0]" not in text and "waypoints[1]" not in text
    page.evaluate("window.weedApp.focusItem('obstacles', 'obs-1')")
    assert "barn (obs-1)" in page.locator(".leaflet-popup .item-form h3").inner_text()
    # The simulator's events count waypoints the same way.
    wait_run(api, start_run(api, created["id"], seed=1))
    page.keyboard.press("4")
    page.locator("#run-events li").first.wait_for()
    events = page.inner_text("#run-events")
    assert "scan at Primary (primary-1) waypoint 1" in events, events
    assert "primary-1:0" not in events and "waypoint 0" not in events


def test_saving_an_empty_mission_says_what_to_do(page: Any) -> None:
    """Item 4: no raw validation text ("Tuple should have at least 1 item") for an empty save."""
    page.keyboard.press("Control+s")
    banner = page.locator("#banner")
    banner.wait_for()
    assert "no waypoints" in banner.inner_text()
    assert "Tuple" not in banner.inner_text() and "at least 1 item" not in banner.inner_text()
