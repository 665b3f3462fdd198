"""The plan comparison on screen agrees with the Result, and numbers waypoints as the map does.

QE2 seed 1: the Result said "primary: 6" while the comparison said "5/6" with the last leg
"—" (it judged arrival on the true position; the robot, on its estimate, had arrived). Legs
were numbered from 0.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import httpx

from tests.api.campaign_samples import walled_mission

from .helpers import open_mission

QE2 = Path(__file__).resolve().parents[2] / "missions" / "mod-qe2-technical.mission.json"


def test_qe2_comparison_reads_the_waypoints_the_result_reads(page: Any, api: httpx.Client) -> None:
    created = api.post("/api/missions", json=json.loads(QE2.read_text())).json()
    page.on("dialog", lambda d: d.accept())
    open_mission(page, created["id"])
    page.keyboard.press("4")
    page.fill("#run-seed", "1")
    page.click("#btn-run")
    page.locator("#compare-body tr[data-row=waypoints]").wait_for(timeout=120_000)
    result = page.locator("#run-summary tr", has_text="waypoints reached").locator("td")
    # Routes are named as the user named them, the id in brackets (issue 21, item 12).
    assert result.inner_text() == "dirt tracks to the copse (primary): 6"
    reached = page.inner_text("#compare-body tr[data-row=waypoints] td")
    assert re.search(r"· 6/6 \(reached as the robot judged", reached), reached
    legs = page.locator("#compare-body table.compare-legs tbody tr")
    cells = [legs.nth(i).locator("td").all_inner_texts() for i in range(legs.count())]
    assert [c[0] for c in cells] == [str(i) for i in range(1, len(cells) + 1)]
    assert cells[0][1] == "1 → 2" and cells[-1][1] == "5 → 6", cells
    assert all(c[3] != "—" for c in cells), cells  # every leg has its time
    # each figure on one line with its unit ("135.0 m" wrapped to two), the table in the panel
    wrapped = page.eval_on_selector_all(
        "#compare-body table.compare-legs td",
        """tds => tds.filter(td => { const r = document.createRange(); r.selectNodeContents(td);
            return r.getClientRects().length > 1; }).map(td => td.textContent)""",
    )
    assert wrapped == [], wrapped
    table = page.locator("#compare-body table.compare-legs").bounding_box()
    panel = page.locator("[data-panel=run]").bounding_box()
    assert table["x"] + table["width"] <= panel["x"] + panel["width"], (table, panel)


def test_a_failed_runs_last_leg_reads_unfinished_with_its_figures(
    page: Any, api: httpx.Client
) -> None:
    """A run blocked by a wall 20 m into its only leg: that leg is measured, not a row of dashes."""
    created = api.post("/api/missions", json=walled_mission("blocked leg")).json()
    open_mission(page, created["id"])
    page.keyboard.press("4")
    page.click("#btn-run")
    page.locator("#compare-body table.compare-legs").wait_for(timeout=120_000)
    assert "failed: blocked" in page.inner_text("#run-status")
    (leg,) = page.locator("#compare-body table.compare-legs tbody tr").all()
    cells = leg.locator("td").all_inner_texts()
    assert cells[1] == "1 → 2" and cells[3] == "unfinished", cells
    assert cells[4] != "—" and cells[5] != "—", cells  # cross-track over the part driven
