"""The Files tab with many missions (issue 21, item 10), in a real Chromium."""

from __future__ import annotations

import uuid
from typing import Any

import httpx

from .conftest import FIXTURES, small_mission

MISSIONS = 60


def test_sixty_missions_fit_the_panel_and_an_uploads_changes_show_at_once(
    page: Any, api: httpx.Client
) -> None:
    tag = uuid.uuid4().hex[:6]
    for k in range(MISSIONS):
        made = api.post(
            "/api/missions",
            # Named as imports name them, after the file: one long word that cannot wrap.
            json=small_mission(f"survey_of_the_northern_field_pass_{k + 1}_{tag}", 3),
        )
        assert made.status_code == 201, made.text
    page.keyboard.press("5")
    page.wait_for_function(
        "n => document.querySelectorAll('#mission-list tbody tr').length >= n", arg=MISSIONS
    )
    panel = page.locator("[data-panel=files]")
    sizes = panel.evaluate("el => [el.scrollWidth, el.clientWidth]")
    assert sizes[0] <= sizes[1], f"the tab scrolls sideways: {sizes}"
    right = panel.bounding_box()["x"] + panel.bounding_box()["width"]
    row = page.locator("#mission-list tbody tr").first
    for column in ("Revision", "Saved"):
        index = page.eval_on_selector_all(
            "#mission-list th", "(els, c) => els.findIndex(e => e.textContent === c)", column
        )
        cell = row.locator("td").nth(index).bounding_box()
        assert cell["x"] + cell["width"] <= right, column
    # no heading is cut: each fits its column, wrapped at most
    cut = page.eval_on_selector_all(
        "#mission-list th",
        "els => els.filter(e => e.scrollWidth > e.clientWidth).map(e => e.textContent)",
    )
    assert cut == [], cut
    delete = row.locator("button", has_text="Delete").bounding_box()
    assert delete["x"] + delete["width"] <= right
    # The upload's change list shows where the user looks, not under the whole list.
    page.set_input_files("#import-file", str(FIXTURES / "field-loop.plan"))
    changes = page.locator("#import-changes")
    changes.wait_for()
    box = changes.bounding_box()
    height = page.viewport_size["height"]
    assert box["y"] >= 0 and box["y"] + min(box["height"], 60) <= height, box
    # The list itself scrolls inside its box: the last mission is reachable.
    last = page.locator("#mission-list tbody tr").last
    last.scroll_into_view_if_needed()
    assert last.bounding_box()["y"] < height
