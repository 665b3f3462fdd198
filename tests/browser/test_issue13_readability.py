"""Readability for a new user: the Key, the help, the Files list, names and format notes."""

from __future__ import annotations

from typing import Any

import httpx

from tests.api.api_wait import start_run, wait_run

from .conftest import FIXTURES, small_mission
from .helpers import open_mission


def test_key_help_and_files_list_say_what_things_are(page: Any, api: httpx.Client) -> None:
    """Item 9: run layers in the Key, B and Alt+N in the help, a headed Files list."""
    page.locator(".legend-key summary").click()
    key = page.inner_text(".legend-key")
    for what in (
        *("actual track", "estimate", "robot", "events", "start (home)", "check error"),
        *("vehicle (link): live position", "vehicle (link): its track", "the waypoint it drives"),
    ):
        assert what in key, key
    page.keyboard.press("?")
    help_text = page.inner_text("#help")
    assert "add a backup route" in help_text and "new mission" in help_text
    page.keyboard.press("Escape")
    api.post("/api/missions", json=small_mission("listed", 2))
    page.keyboard.press("5")
    page.locator("#mission-list tr td.m-name").first.wait_for()
    headers = page.eval_on_selector_all("#mission-list th", "els => els.map(e => e.textContent)")
    assert headers[:3] == ["Mission", "Revision", "Routes · waypoints"]
    buttons = page.locator("#mission-list tbody tr").first.locator("button").all_inner_texts()
    assert any("Revisions" in b for b in buttons) and any("Delete" in b for b in buttons)


def test_an_imported_file_is_named_after_it_and_drops_show_before_download(page: Any) -> None:
    """Item 9: a nameless import takes its file name; the format's losses show on choosing."""
    page.keyboard.press("5")
    page.set_input_files("#import-file", str(FIXTURES / "field-loop.plan"))
    page.locator("#import-result .ok").wait_for()
    assert page.input_value("#mission-name") == "field-loop"
    downloads: list[Any] = []
    page.on("download", downloads.append)
    page.select_option("#export-format", "gpx")
    note = page.locator("#export-note .warn-box, #export-note .ok")
    note.wait_for()
    assert "GPX" in note.inner_text()
    assert downloads == []  # told before anything was downloaded


def test_temperature_lines_have_six_distinct_hues(page: Any) -> None:
    """Item 9: the six driver temperature lines do not share near-identical colours."""
    colours: list[str] = page.evaluate(
        """async () => {
            const src = await (await fetch('/js/plots.js')).text();
            return JSON.parse(src.match(/DRIVER_COLOURS = (\\[[^\\]]*\\])/)[1]);
        }"""
    )
    rgb = [tuple(int(c[i : i + 2], 16) for i in (1, 3, 5)) for c in colours]
    closest = min(
        sum((a - b) ** 2 for a, b in zip(p, q, strict=True)) ** 0.5
        for k, p in enumerate(rgb)
        for q in rgb[k + 1 :]
    )
    assert len(rgb) == 6 and closest > 90, f"two driver colours only {closest:.0f} apart"


def test_events_at_one_spot_fan_out_instead_of_stacking(page: Any, api: httpx.Client) -> None:
    """Item 9: the start and a scan at the first waypoint are two icons side by side."""
    mission = small_mission("stacked events", 2)
    mission["routes"][0]["waypoints"][0]["scan"] = {"sweep_deg": 90, "rate_deg_s": 30}
    mission["settings"] = {"perfect_sensing": True}
    created = api.post("/api/missions", json=mission).json()
    run = wait_run(api, start_run(api, created["id"], seed=2))
    open_mission(page, created["id"])
    page.keyboard.press("4")
    page.evaluate("id => window.weedApp.run.open(id)", run["id"])
    page.locator(".event-icon").first.wait_for()
    boxes = [page.locator(".event-icon").nth(k).bounding_box() for k in range(2)]
    centres = {(round(b["x"]), round(b["y"])) for b in boxes if b}
    assert len(centres) == 2, f"two events drawn on one spot: {boxes}"
