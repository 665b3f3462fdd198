"""Nothing of an earlier mission, cell value or run stays on screen when it no longer applies."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import httpx

from tests.api.api_wait import start_run, wait_run

from .conftest import small_mission
from .helpers import open_mission, rendered
from .test_run import RUN_TIMEOUT_S

FINALE = Path(__file__).resolve().parents[2] / "missions" / "mod-finale.mission.json"
# Every map layer's tooltip text: what hovering the map can name.
TOOLTIPS = """() => { const out = []; window.weedApp.map.eachLayer(l => {
    const t = l.getTooltip && l.getTooltip(); if (t) out.push(String(t.getContent())); });
    return out; }"""


def _open_from_files(page: Any, name: str) -> None:
    page.keyboard.press("5")
    page.locator("#mission-list a", has_text=name).first.click()
    page.wait_for_function(f"() => window.weedApp.history.mission.name === {json.dumps(name)}")


def test_items_of_an_earlier_mission_leave_the_map(page: Any, api: httpx.Client) -> None:
    """Item 2: the finale's targets and fence go with it, also while the world was hidden."""
    finale = json.loads(FINALE.read_text())
    created = api.post("/api/missions", json=finale).json()
    api.post("/api/missions", json=small_mission("plain field", 3))
    open_mission(page, created["id"])
    assert any("unexpected fence" in t for t in page.evaluate(TOOLTIPS))
    page.keyboard.press("w")  # hide the world layer, then open another mission
    _open_from_files(page, "plain field")
    page.keyboard.press("w")  # and show the world again
    tips = page.evaluate(TOOLTIPS)
    assert not any("unexpected fence" in t or "IED" in t for t in tips), tips
    assert page.locator(".target-icon").count() == 0
    # New, then F (fit) and adding points: no finale waypoint or item comes back.
    open_mission(page, created["id"])
    page.keyboard.press("w")
    page.click("#btn-new")
    page.keyboard.press("w")
    page.keyboard.press("f")
    assert [t for t in page.evaluate(TOOLTIPS) if not t.startswith("Start (home)")] == []
    assert page.evaluate("window.weedApp.routes.views.map(v => v.markers.length)") == [0]


def test_a_rejected_cell_value_goes_after_undo(page: Any, api: httpx.Client) -> None:
    """Item 8: a value the table refused does not stay in its cell after an undo."""
    created = api.post("/api/missions", json=small_mission("cells", 3)).json()
    open_mission(page, created["id"])
    page.keyboard.press("2")
    pause = page.locator(".wp-row:not(.wp-head) input.c-pause").nth(0)
    pause.fill("4")
    pause.press("Enter")
    rendered(page)  # the table redraws after the edit; the next cell is typed into the new one
    speed = page.locator(".wp-row:not(.wp-head) input.c-speed").nth(1)
    speed.fill("99")
    speed.press("Enter")
    assert "invalid" in (speed.get_attribute("class") or "")
    page.locator("#map").click(position={"x": 5, "y": 400})
    page.keyboard.press("Control+z")  # undoes the pause; the refused speed must go too
    rendered(page)
    assert pause.input_value() == ""
    assert speed.input_value() == ""
    assert "invalid" not in (speed.get_attribute("class") or "")


def test_boxes_of_an_earlier_mission_go_when_another_opens(page: Any, api: httpx.Client) -> None:
    """Item 8: the revisions list of one mission does not stay under another."""
    first = api.post("/api/missions", json=small_mission("first of two", 3)).json()
    api.post("/api/missions", json=small_mission("second of two", 3))
    open_mission(page, first["id"])
    page.keyboard.press("5")
    page.locator(f"#mission-list tr[data-id='{first['id']}'] button[title=revisions]").click()
    page.locator("#revisions tr").first.wait_for()
    _open_from_files(page, "second of two")
    assert page.locator("#revisions tr").count() == 0


def test_reopening_a_mission_shows_its_latest_run_named_by_time_and_seed(
    page: Any, api: httpx.Client
) -> None:
    """Item 8: the latest run is shown at once; runs are named by time and seed, not hex."""
    mission = small_mission("ran before", 2)
    mission["settings"] = {"perfect_sensing": True}
    created = api.post("/api/missions", json=mission).json()
    run = wait_run(api, start_run(api, created["id"], seed=5), timeout_s=RUN_TIMEOUT_S)
    assert run["status"] == "completed", run
    open_mission(page, created["id"])
    page.keyboard.press("4")
    page.locator("path.run-track").wait_for()
    assert page.evaluate("window.weedApp.run.current.id") == run["id"]
    link = page.locator(f"#run-list tr[data-run='{run['id']}'] a")
    assert "seed 5" in link.inner_text() and run["id"][:8] not in link.inner_text()


def test_a_run_of_another_mission_does_not_show_on_a_new_one(page: Any, api: httpx.Client) -> None:
    """Item 8: a running run is listed as running; a new mission's Run tab starts clean."""
    mission = small_mission("long one", 2)
    mission["routes"][0]["waypoints"][1] = {"lat": 51.19, "lon": -2.03}
    created = api.post("/api/missions", json=mission).json()
    open_mission(page, created["id"])
    page.keyboard.press("4")
    page.click("#btn-run")
    page.wait_for_function(
        "() => /running/.test(document.getElementById('run-status').textContent)",
        timeout=RUN_TIMEOUT_S * 1000,
    )
    page.locator("#run-list td.st-running").wait_for()
    run_id = page.evaluate("window.weedApp.run.runningId")
    page.on("dialog", lambda d: d.accept())
    page.click("#btn-new")
    page.keyboard.press("4")
    assert page.inner_text("#run-status") == ""
    assert page.locator("#run-progress").is_hidden()
    assert page.locator("#btn-cancel-run").is_hidden()
    api.post(f"/api/runs/{run_id}/cancel")


def _save(page: Any, revision: int) -> None:
    page.keyboard.press("Control+s")
    page.wait_for_function(
        f"() => /^rev {revision}$/.test(document.getElementById('save-state').textContent)"
    )


def _budget(page: Any, minutes: str) -> None:
    box = page.locator("#mission-settings label.field", has_text="time budget").locator("input")
    box.fill(minutes)
    box.press("Enter")
    page.locator("#map").click(position={"x": 5, "y": 400})


def test_two_tabs_merge_field_wise_and_choose_where_they_collide(
    page: Any, api: httpx.Client
) -> None:
    """Item 6: unrelated edits of two tabs merge; a collision shows a diff; newer is noticed."""
    created = api.post("/api/missions", json=small_mission("two tabs", 3)).json()
    open_mission(page, created["id"])
    other = page.context.new_page()
    other.goto(page.url)
    other.wait_for_selector("body.ready")
    # Tab 2 sets the budget to 45 min and saves; tab 1 hears of it at once.
    _budget(other, "45")
    _save(other, 2)
    page.locator("#banner .newer-msg", has_text="Revision 2").wait_for()
    # Tab 1 renames the mission (unrelated) and saves: both changes are kept.
    page.fill("#mission-name", "two tabs renamed")
    page.press("#mission-name", "Enter")
    page.locator("#map").click(position={"x": 5, "y": 400})
    _save(page, 3)
    stored = api.get(f"/api/missions/{created['id']}").json()["mission"]
    assert stored["settings"]["time_budget_s"] == 45 * 60
    assert stored["name"] == "two tabs renamed"
    # Both change the budget: tab 2 (still at revision 2) gets a diff and keeps its own.
    _budget(page, "30")
    _save(page, 4)
    _budget(other, "50")
    other.keyboard.press("Control+s")
    row = other.locator("#banner tr.diff-row", has_text="settings.time_budget_s")
    row.wait_for()
    assert "1800" in row.inner_text() and "3000" in row.inner_text()
    assert api.get(f"/api/missions/{created['id']}").json()["revision"] == 4  # nothing lost
    other.click("#btn-save-merged")
    other.wait_for_function(
        "() => /^rev 5$/.test(document.getElementById('save-state').textContent)"
    )
    stored = api.get(f"/api/missions/{created['id']}").json()["mission"]
    assert stored["settings"]["time_budget_s"] == 50 * 60
    assert stored["name"] == "two tabs renamed"  # tab 1's rename survived tab 2's save
    other.close()


def test_a_cancelled_run_reads_how_far_it_got_and_ends_once(page: Any, api: httpx.Client) -> None:
    """Item 8: a cancelled run does not read "100 %" nor count two mission ends."""
    mission = small_mission("cancel me", 2)
    mission["routes"][0]["waypoints"][1] = {"lat": 51.19, "lon": -2.03}
    created = api.post("/api/missions", json=mission).json()
    open_mission(page, created["id"])
    page.keyboard.press("4")
    page.click("#btn-run")
    page.wait_for_function(
        "() => /running/.test(document.getElementById('run-status').textContent)",
        timeout=RUN_TIMEOUT_S * 1000,
    )
    page.click("#btn-cancel-run")
    page.wait_for_function(
        "() => /cancel/.test(document.getElementById('run-status').textContent)",
        timeout=RUN_TIMEOUT_S * 1000,
    )
    assert "100 %" not in page.inner_text("#run-status")
    run_id = api.get(f"/api/missions/{created['id']}/runs").json()[0]["id"]
    page.evaluate("id => window.weedApp.run.open(id)", run_id)
    chip = page.locator("#event-legend .chip", has_text="mission end")
    chip.wait_for()
    assert chip.inner_text() == "mission end × 1"
