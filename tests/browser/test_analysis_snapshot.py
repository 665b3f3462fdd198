"""While a campaign runs, every figure of a redraw is of one snapshot of its runs.

Seen: "27/100 · success so far 96 %" on the status line, "100 % succeeded … 24 of 100" in the
Result and "completed 16 (67 %)" in Outcomes at the same moment: counters, the summary and the
rows were each of another instant. The screen is sampled while a campaign runs, and in every
sample the status line, the headline, the outcome counts and the table must agree.
"""

from __future__ import annotations

import re
from typing import Any

import httpx

from tests.api.campaign_samples import ll

from .test_analysis import CAMPAIGN_TIMEOUT_MS, _open

SAMPLE = """() => {
  const status = document.getElementById('campaign-status').textContent;
  const head = document.querySelector('.campaign-headline');
  const bars = [...document.querySelectorAll('[data-chart=outcomes] tr td.num')];
  return {
    status,
    success: document.getElementById('campaign-success')?.textContent ?? null,
    headline: head ? head.textContent : null,
    outcomes: bars.map((td) => td.textContent),
    table: document.querySelectorAll('#campaign-runs tbody tr').length,
  };
}"""


def _corridor(name: str) -> dict[str, Any]:
    """An 80 m route in a 12 m wide fenced corridor: random parked cars sometimes close it."""
    fence = [ll(-10, -6), ll(90, -6), ll(90, 6), ll(-10, 6)]
    return {
        "format": "weed-mission",
        "version": 1,
        "name": name,
        "origin": ll(0, 0),
        "routes": [{"id": "primary", "waypoints": [ll(0, 0), ll(80, 0)]}],
        "geofence": {"points": fence},
        "settings": {"time_budget_s": 600, "progress": {"time_allowance_s": 30}},
    }


def test_live_figures_of_one_redraw_agree_with_each_other(page: Any, api: httpx.Client) -> None:
    mid = api.post("/api/missions", json=_corridor("live snapshot")).json()["id"]
    spec = {"runs": 150, "seed": 3, "vary": ["world.unknown_obstacles=0:12"]}
    r = api.post(f"/api/missions/{mid}/campaigns", json=spec)
    assert r.status_code == 202, r.text
    _open(page, mid)
    samples: list[dict[str, Any]] = []
    page.wait_for_function(
        "() => /running/.test(document.getElementById('campaign-status').textContent)",
        timeout=CAMPAIGN_TIMEOUT_MS,
    )
    while True:
        sample = page.evaluate(SAMPLE)
        if not sample["status"].startswith("running"):
            break
        if sample["headline"]:
            samples.append(sample)
        page.wait_for_timeout(150)
    assert len(samples) >= 3, f"too few live samples to judge: {samples}"
    for s in samples:
        m = re.match(r"running · (\d+) / 150 runs · success so far (\d+|—) ?%?", s["status"])
        assert m, s
        n = int(m.group(1))
        shown = re.search(r"(\d+) of 150 runs", s["headline"])
        assert shown, s
        counts = [int(text.split(" ")[0]) for text in s["outcomes"]]
        # one count everywhere: status line, headline, outcome bars, table rows
        assert (n, int(shown.group(1)), sum(counts), s["table"]) == (n, n, n, n), s
        assert s["success"].replace(" ", "") == f"{m.group(2)}%".replace(" ", ""), s
