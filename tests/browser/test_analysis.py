"""The Analysis tab in Chromium: run a small campaign, read its result and its failure layer."""

from __future__ import annotations

from typing import Any

import httpx

from tests.api.campaign_samples import walled_mission

from .helpers import open_mission

CAMPAIGN_TIMEOUT_MS = 150_000


def _open(page: Any, mission_id: str) -> None:
    open_mission(page, mission_id)
    page.click("[data-tab=analysis]")


def _start(page: Any, runs: int, seed: int) -> None:
    page.fill("#campaign-runs-count", str(runs))
    page.fill("#campaign-seed", str(seed))
    page.click("#btn-campaign-start")
    # "of N runs": the status of an earlier campaign (of another size) must not pass for it.
    page.wait_for_function(
        f"() => /Campaign (completed|failed|cancelled): \\d+ of {runs} runs/.test("
        "document.getElementById('campaign-status').textContent)",
        timeout=CAMPAIGN_TIMEOUT_MS,
    )


def test_a_campaign_from_the_analysis_tab_shows_its_result_and_failures(
    page: Any, api: httpx.Client
) -> None:
    created = api.post("/api/missions", json=walled_mission("walled in the browser")).json()
    _open(page, created["id"])
    page.click("#btn-vary-add")
    page.fill(".vary-row .vary-key", "robot.gps.sigma_m")
    page.fill(".vary-row .vary-spec", "0.5:2")
    _start(page, 4, 5)
    assert "completed: 4 of 4 runs" in page.inner_text("#campaign-status")
    assert page.inner_text("#campaign-success") == "0 %"
    assert "Wilson" in page.inner_text("#campaign-ci")
    assert page.locator("[data-chart=outcomes] tr[data-outcome='failed/blocked']").count() == 1
    assert page.locator("[data-chart=time]").count() == 1
    assert page.locator("[data-chart=sensitivity][data-key='robot.gps.sigma_m'] rect").count() > 1
    # The failure layer: clustered markers on the map that account for every failed run.
    page.locator(".failure-cluster").first.wait_for()
    counts = page.eval_on_selector_all(
        ".failure-cluster span", "els => els.map(e => Number(e.dataset.count))"
    )
    assert sum(counts) == 4
    # The runs table: one row per run, sortable.
    assert page.locator("#campaign-runs tbody tr").count() == 4
    page.click("#campaign-runs th[data-sort=seed]")
    page.click("#campaign-runs th[data-sort=seed]")
    seeds = page.eval_on_selector_all(
        "#campaign-runs tbody tr", "els => els.map(e => Number(e.children[2].textContent))"
    )
    assert seeds == [8, 7, 6, 5]
    # The varied key's column (the last) can be brought into view by scrolling the table's own
    # box, as a user does (it was cut at the panel's edge, out of reach).
    last = page.locator("#campaign-runs th").last
    assert last.get_attribute("title") == "robot.gps.sigma_m"
    page.locator("#campaign-runs").evaluate("t => { t.parentElement.scrollLeft = 1e6; }")
    panel = page.locator("[data-panel=analysis]").bounding_box()
    box = last.bounding_box()
    assert box["x"] + box["width"] <= panel["x"] + panel["width"] + 0.5, (box, panel)
    # Leaving the tab takes the layer off the map; coming back shows it again.
    page.click("[data-tab=mission]")
    assert page.locator(".failure-cluster").count() == 0
    page.click("[data-tab=analysis]")
    page.locator(".failure-cluster").first.wait_for()

    # Pin it, run a second campaign, and the two are compared side by side.
    page.click("#btn-campaign-pin")
    page.locator(".vary-row button").click()  # no variation this time
    _start(page, 2, 20)
    page.locator("#campaign-compare-table").wait_for(timeout=30_000)
    assert "success rate" in page.inner_text("#campaign-compare-table")
    assert len(api.get(f"/api/missions/{created['id']}/campaigns").json()) == 2

    # Replay a run: it becomes an ordinary run, followed in the Run tab.
    page.click("#campaign-runs tbody tr[data-index='0'] button.replay-run")
    page.wait_for_function(
        "() => /completed|failed/.test(document.getElementById('run-status').textContent)",
        timeout=CAMPAIGN_TIMEOUT_MS,
    )
    runs = api.get(f"/api/missions/{created['id']}/runs").json()
    assert len(runs) == 1 and runs[0]["seed"] == 20
    assert "campaign" in runs[0]["name"]
    assert page.locator("[data-tab=run][aria-selected=true]").count() == 1
