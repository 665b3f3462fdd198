"""A failed mission reads as failed on screen: the status line, progress, run list and summary.

QE3: the simulation runs to its end but the robot drives off the bank and is disabled. The
screen said a green "completed · 100 %" and "completed (disabled)"; it must say the mission's
outcome, the API's ``outcome``, the same way everywhere.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import httpx

from .helpers import open_mission

QE3 = Path(__file__).resolve().parents[2] / "missions" / "mod-qe3-village.mission.json"
RUN_TIMEOUT_S = 120.0


def test_a_disabled_robot_shows_failed_disabled_everywhere_the_run_appears(
    page: Any, api: httpx.Client
) -> None:
    created = api.post("/api/missions", json=json.loads(QE3.read_text())).json()
    page.on("dialog", lambda d: d.accept())  # "this mission has errors: run it anyway?"
    open_mission(page, created["id"])
    page.keyboard.press("4")
    page.fill("#run-seed", "1")
    page.click("#btn-run")
    page.wait_for_function(
        "() => document.getElementById('run-status').dataset.outcome",
        timeout=RUN_TIMEOUT_S * 1000,
    )
    status = page.inner_text("#run-status")
    assert status.startswith("failed: disabled"), status
    assert "completed" not in status and "100 %" not in status
    assert "st-failed" in page.get_attribute("#run-status", "class")
    assert page.evaluate("document.getElementById('run-progress').value") < 1.0
    run = api.get(f"/api/missions/{created['id']}/runs").json()[0]
    assert run["outcome"] == "failed/disabled"
    cell = page.locator(f"#run-list tr[data-run='{run['id']}'] td.st")
    cell.wait_for()
    assert cell.inner_text() == "failed: disabled"
    page.wait_for_function(
        "() => /outcome/.test(document.getElementById('run-summary').textContent)"
    )
    row = page.locator("#run-summary tr", has_text="outcome")
    assert row.locator("td").inner_text() == "failed: disabled"
    assert "completed" not in page.inner_text("#run-summary")
