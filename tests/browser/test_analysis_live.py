"""The Analysis tab in Chromium: live redraws fetch only new rows; deleting a campaign."""

from __future__ import annotations

from typing import Any

import httpx
import pytest

from tests.api.campaign_samples import walled_mission

from .test_analysis import CAMPAIGN_TIMEOUT_MS, _open

pytestmark = pytest.mark.browser


def test_live_redraws_fetch_only_new_rows_and_the_result_has_every_run(
    page: Any, api: httpx.Client
) -> None:
    created = api.post("/api/missions", json=walled_mission("live rows")).json()
    urls: list[str] = []
    page.on("request", lambda r: urls.append(r.url) if "/api/campaigns/" in r.url else None)
    _open(page, created["id"])
    page.fill("#campaign-runs-count", "40")
    page.click("#btn-campaign-start")
    # While it runs, the delete button is off: a running campaign must be cancelled first.
    page.wait_for_function(
        "() => document.querySelector('#btn-campaign-delete[disabled]') !== null",
        timeout=CAMPAIGN_TIMEOUT_MS,
    )
    page.wait_for_function(
        "() => /Campaign (completed|failed|cancelled)/.test("
        "document.getElementById('campaign-status').textContent)",
        timeout=CAMPAIGN_TIMEOUT_MS,
    )
    assert "completed: 40 of 40 runs" in page.inner_text("#campaign-status")
    runs = [u for u in urls if "/runs" in u and "/replay" not in u]
    assert len(runs) >= 2, runs  # at least one live redraw before the final one
    assert runs[0].endswith("/runs")  # the first fetch takes everything there is
    assert all("after=" in u for u in runs[1:]), runs
    assert not any(u.endswith("/failures") for u in urls)  # drawn from the rows
    # Merged from the increments, the table and the map hold every run exactly once.
    page.wait_for_selector("#campaign-runs tbody tr")
    indices = page.eval_on_selector_all(
        "#campaign-runs tbody tr", "els => els.map(e => Number(e.dataset.index))"
    )
    assert sorted(indices) == list(range(40))
    # The failure markers (clustered) account for every failed run.
    page.wait_for_function(
        "() => [...document.querySelectorAll('.failure-cluster span')]"
        ".reduce((n, e) => n + Number(e.dataset.count), 0) === 40"
    )


def test_delete_asks_first_then_removes_the_campaign_and_its_rows(
    page: Any, api: httpx.Client
) -> None:
    created = api.post("/api/missions", json=walled_mission("delete in the browser")).json()
    mid = created["id"]
    ident = api.post(f"/api/missions/{mid}/campaigns", json={"runs": 2}).json()["id"]
    _open(page, mid)
    page.wait_for_function(
        "() => /Campaign completed/.test(document.getElementById('campaign-status').textContent)"
        " || document.querySelector('#btn-campaign-delete:not([disabled])')",
        timeout=CAMPAIGN_TIMEOUT_MS,
    )
    page.wait_for_selector("#btn-campaign-delete:not([disabled])", timeout=CAMPAIGN_TIMEOUT_MS)
    asked: list[str] = []

    def refuse(dialog: Any) -> None:
        asked.append(dialog.message)
        dialog.dismiss()

    page.once("dialog", refuse)
    page.click("#btn-campaign-delete")
    assert asked and "2 of 2 runs" in asked[0]
    assert api.get(f"/api/campaigns/{ident}").status_code == 200  # said no: nothing gone

    page.once("dialog", lambda d: d.accept())
    page.click("#btn-campaign-delete")
    page.wait_for_function(
        "() => /No campaigns yet/.test(document.getElementById('campaign-list').textContent)"
    )
    assert api.get(f"/api/campaigns/{ident}").status_code == 404
    assert api.get(f"/api/campaigns/{ident}/runs").status_code == 404
    assert api.get(f"/api/missions/{mid}/campaigns").json() == []
    assert "deleted" in page.inner_text("#campaign-result")
