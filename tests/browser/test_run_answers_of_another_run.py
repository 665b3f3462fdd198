"""Answers for a run the Run tab no longer shows are dropped, however late they come.

Seen once in three tries: the Result table showed run 17 while the map track, events and plan
comparison were of the run opened before it, whose answers had come in last. Here the old
run's answers are held back on purpose (Playwright route interception) until the new run is
fully drawn; once they are let through, nothing on screen may change.
"""

from __future__ import annotations

import contextlib
import time
from typing import Any

import httpx

from tests.api.api_wait import start_run, wait_run

from .conftest import small_mission
from .helpers import open_mission


def _screen(page: Any) -> dict[str, Any]:
    """What the Run tab shows of the open run: its record, summary, events, track, comparison."""
    state: dict[str, Any] = page.evaluate(
        """() => {
          const run = window.weedApp.run;
          const t = run.overlay.track;
          return {
            current: run.current?.id ?? null,
            summary: document.getElementById('run-summary').innerText,
            events: document.getElementById('run-events').innerText,
            compare: document.getElementById('run-compare').innerText,
            track: t ? [t.t_s.length, t.lat.at(-1), t.lon.at(-1)] : null,
            plots: document.querySelectorAll('#run-plots .plot').length,
          };
        }"""
    )
    return state


def test_a_late_answer_for_the_run_opened_before_draws_nothing(
    page: Any, api: httpx.Client
) -> None:
    mission = small_mission("two runs", 4)
    mission["settings"] = {"time_budget_s": 600}
    mid = api.post("/api/missions", json=mission).json()["id"]
    old = wait_run(api, start_run(api, mid, seed=1), timeout_s=120)["id"]
    new = wait_run(api, start_run(api, mid, seed=2), timeout_s=120)["id"]
    assert api.get(f"/api/runs/{old}/track").json() != api.get(f"/api/runs/{new}/track").json()

    held: list[Any] = []
    holding = {"on": True}

    def hold(route: Any) -> None:
        if holding["on"]:
            held.append(route)
        else:
            route.continue_()

    page.route(f"**/api/runs/{old}**", hold)
    open_mission(page, mid)
    page.keyboard.press("4")
    page.locator(f"#run-list tr[data-run='{old}'] a").click()  # its answers are held
    deadline = time.monotonic() + 10
    while not held and time.monotonic() < deadline:
        page.wait_for_timeout(100)
    assert held, "the old run was not asked for"
    page.locator(f"#run-list tr[data-run='{new}'] a").click()
    page.wait_for_function(
        "id => window.weedApp.run.current?.id === id"
        " && document.querySelector('#compare-body table.compare-legs')"
        " && document.querySelectorAll('#run-plots .plot').length > 0",
        arg=new,
        timeout=60_000,
    )
    page.wait_for_timeout(500)
    before = _screen(page)
    assert before["current"] == new and before["track"] is not None
    # Now let the old run's answers through, late: the screen must not change.
    holding["on"] = False
    for route in held:
        with contextlib.suppress(Exception):  # aborted by the page: what it should do
            route.continue_()
    page.wait_for_timeout(3000)
    after = _screen(page)
    assert after == before
