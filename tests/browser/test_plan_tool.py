"""The editor's Plan tool in Chromium: draw the survey and an interest area, Generate, Accept, run.

A 300 m square with one house near Copehill Down, a 10-minute budget and the person class
(48 m identification range): planned in well under a second of CPU, simulated in seconds.
"""

from __future__ import annotations

import math
from decimal import ROUND_HALF_UP, Decimal
from typing import Any

import httpx
import pytest

from weed_core.geo import destination

from .conftest import small_mission
from .helpers import open_mission

LAT0, LON0 = 51.18, -2.03
PLAN_TIMEOUT_S = 180.0
RUN_TIMEOUT_S = 240.0


def at(east_m: float, north_m: float) -> tuple[float, float]:
    """(lat, lon) of a point east/north of home."""
    lat, lon = destination(LAT0, LON0, 0.0, north_m)
    return destination(lat, lon, 90.0, east_m)


def square(cx: float, cy: float, half: float) -> list[tuple[float, float]]:
    corners = ((-half, -half), (half, -half), (half, half), (-half, half))
    return [at(cx + x, cy + y) for x, y in corners]


def click_at(page: Any, lat: float, lon: float) -> None:
    """Click the map where (lat, lon) is shown now."""
    p = page.evaluate("([a, o]) => weedApp.map.latLngToContainerPoint([a, o])", [lat, lon])
    box = page.locator("#map").bounding_box()
    page.mouse.click(box["x"] + p["x"], box["y"] + p["y"])


def draw(page: Any, button: str, corners: list[tuple[float, float]]) -> None:
    """Press a Plan tab drawing button, click the corners, close on the first."""
    page.click(button)
    for lat, lon in corners:
        click_at(page, lat, lon)
    click_at(page, *corners[0])


def survey_mission() -> dict[str, Any]:
    mission = small_mission("plan tool", 1)
    mission["geofence"] = {"points": [{"lat": a, "lon": o} for a, o in square(0, 0, 150)]}
    house = square(40, -50, 10)
    mission["obstacles"] = [
        {"id": "house-1", "name": "house", "kind": "building", "height_m": 5,
         "points": [{"lat": a, "lon": o} for a, o in house]}
    ]  # fmt: skip
    mission["settings"] = {"perfect_sensing": True, "time_budget_s": 600}
    return mission


@pytest.mark.slow
def test_draw_generate_accept_then_run_the_plan(page: Any, api: httpx.Client) -> None:
    created = api.post("/api/missions", json=survey_mission()).json()
    mid = created["id"]
    open_mission(page, mid)
    page.keyboard.press("7")
    page.evaluate(f"weedApp.map.setView([{LAT0}, {LON0}], 17, {{animate: false}})")

    draw(page, "#btn-plan-survey", square(0, 20, 110))
    page.fill("#plan-interest-value", "3")
    draw(page, "#btn-plan-interest", square(50, 70, 25))
    mission = page.evaluate("weedApp.history.mission")
    assert len(mission["survey"]["area"]) == 4
    assert [a["value"] for a in mission["interest_areas"]] == [3]
    # Drawing is an ordinary edit: undone and redone like any other.
    page.keyboard.press("Control+z")
    assert page.evaluate("weedApp.history.mission.interest_areas.length") == 0
    page.keyboard.press("Control+Shift+z")
    assert page.evaluate("weedApp.history.mission.interest_areas.length") == 1

    page.fill("#plan-candidates", "2")
    page.fill("#plan-backups", "1")
    page.select_option("#plan-target", "person")
    page.click("#btn-plan-generate")  # saves the drawn areas (revision 2), then plans
    rows = page.locator("#plan-table tr.plan-row")
    rows.nth(1).wait_for(timeout=PLAN_TIMEOUT_S * 1000)
    assert api.get(f"/api/missions/{mid}").json()["mission"]["interest_areas"][0]["value"] == 3

    # What the table and the map show is what the API answered.
    plan_id = page.evaluate("weedApp.plan.plan.id")
    plan = api.get(f"/api/plans/{plan_id}").json()
    assert plan["status"] == "completed" and plan["mission_revision"] == 2
    chosen = plan["chosen"]
    best = plan["candidates"][chosen]
    assert rows.nth(chosen).locator(".plan-chosen").count() == 1
    assert rows.nth(chosen).locator(".plan-coverage").inner_text() == (
        f"{100 * best['coverage']:.1f} %"
    )

    # Each backup with both its figures: overlap (the whole route), detour overlap; rounded
    # half up from the exact double, as the page's toFixed does.
    def pct(rate: float) -> str:
        return f"{Decimal(rate * 100).quantize(Decimal(1), ROUND_HALF_UP)} %"

    backups = "\n".join(  # one a line
        f"{b['id']} {pct(b['overlap'])} · {pct(b['detour_overlap'])}" for b in best["backups"]
    )
    assert rows.nth(chosen).locator(".plan-backups").inner_text() == (backups or "none")
    # the table fits the panel (it was cut at the right, the backups out of view)
    wrap = page.locator("[data-panel=plan] .table-wrap")
    assert wrap.evaluate("el => el.scrollWidth <= el.clientWidth"), "the plan table is too wide"
    assert page.locator("path.plan-scan").count() == best["scan_points"] > 0
    assert page.locator("path.plan-primary").count() == 1
    assert page.locator("path.plan-candidate-point").count() == len(plan["candidate_points"])

    page.click("#btn-plan-accept")
    page.wait_for_function("() => document.getElementById('save-state').textContent === 'rev 3'")
    saved = api.get(f"/api/missions/{mid}").json()
    assert saved["revision"] == 3 and saved["mission"] == best["mission"]
    editor = page.evaluate("weedApp.history.mission.routes")
    assert [len(r["waypoints"]) for r in editor] == [
        len(r["waypoints"]) for r in best["mission"]["routes"]
    ]
    # The new route is the mission's own now: the route layers hold exactly its waypoints.
    n_primary = len(best["mission"]["routes"][0]["waypoints"])
    assert n_primary >= 2 and page.evaluate("weedApp.routes.bounds() !== null")
    drawn = page.evaluate("weedApp.history.mission.routes[0].waypoints.map(w => [w.lat, w.lon])")
    assert drawn == [[w["lat"], w["lon"]] for w in best["mission"]["routes"][0]["waypoints"]]

    page.keyboard.press("3")
    page.evaluate("weedApp.checks.settle()")
    checked = "() => !/Checking/.test(document.getElementById('check-list').innerText)"
    page.wait_for_function(checked)
    assert page.locator("#check-list .issue.error, #check-list .issue.problem").count() == 0
    assert page.evaluate("weedApp.checks.errors().length") == 0

    # Undo brings the hand-made route back; redo the plan again (saved, nothing to save).
    page.keyboard.press("Control+z")
    assert len(page.evaluate("weedApp.history.mission.routes")[0]["waypoints"]) == 1
    page.keyboard.press("Control+Shift+z")
    assert len(page.evaluate("weedApp.history.mission.routes")[0]["waypoints"]) == n_primary
    page.wait_for_function("() => document.getElementById('save-state').textContent === 'rev 3'")

    page.keyboard.press("4")
    page.click("#btn-run")
    page.locator("#run-progress").wait_for()
    page.wait_for_function(
        "() => /completed|failed/.test(document.getElementById('run-status').textContent)",
        timeout=RUN_TIMEOUT_S * 1000,
    )
    assert "completed" in page.inner_text("#run-status")
    runs = api.get(f"/api/missions/{mid}/runs").json()
    assert runs[0]["status"] == "completed" and runs[0]["mission_revision"] == 3
    # The planned-against-actual view (the paper's Figure 17) works on it like on any plan.
    compared = api.get(f"/api/runs/{runs[0]['id']}/comparison")
    assert compared.status_code == 200, compared.text


def _pct(rate: float) -> str:
    """The page's pct(): whole per cent, rounded half up as toFixed does."""
    return f"{math.floor(100 * rate + 0.5)} %"


def _clock(seconds: float) -> str:
    """The page's fmtDuration: m:ss or h:mm:ss, rounded half up as Math.round does."""
    s = math.floor(seconds + 0.5)
    return (
        f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"
    )


@pytest.mark.slow
def test_cancel_then_evaluated_candidates_show_the_apis_figures(
    page: Any, api: httpx.Client
) -> None:
    mission = survey_mission()
    mission["survey"] = {"area": None, "target_class": "person", "reserve_fraction": 0.1}
    mission["interest_areas"] = [
        {
            "id": "market",
            "value": 2,
            "points": [{"lat": a, "lon": o} for a, o in square(50, 70, 25)],
        }
    ]
    mid = api.post("/api/missions", json=mission).json()["id"]
    open_mission(page, mid)
    page.keyboard.press("7")
    page.fill("#plan-candidates", "2")
    page.fill("#plan-backups", "0")
    page.fill("#plan-evaluate", "200")
    page.click("#btn-plan-generate")
    page.wait_for_function(
        "() => /evaluating/.test(document.getElementById('plan-status').textContent)",
        timeout=PLAN_TIMEOUT_S * 1000,
    )
    page.click("#btn-plan-cancel")
    page.wait_for_function(
        "() => /Plan cancelled/.test(document.getElementById('plan-status').textContent)",
        timeout=60_000,
    )
    assert page.locator("#btn-plan-generate").is_enabled()

    page.fill("#plan-evaluate", "2")
    page.click("#btn-plan-generate")
    rows = page.locator("#plan-table tr.plan-row")
    rows.nth(1).wait_for(timeout=PLAN_TIMEOUT_S * 1000)
    plan = api.get(f"/api/plans/{page.evaluate('weedApp.plan.plan.id')}").json()
    assert plan["options"]["evaluate"] == 2
    for i, cand in enumerate(plan["candidates"]):
        low, high = cand["success_ci95"]
        text = rows.nth(i).locator(".plan-success").inner_text()
        assert text == f"{_pct(cand['success_rate'])} [{_pct(low)} – {_pct(high)}]"
        cells = rows.nth(i).locator("td").all_inner_texts()
        assert f"{cand['targets_identified_mean']:.2f}" in cells
        assert f"{_clock(cand['estimate_s'])} / {_clock(plan['budget_s'])}" in cells
    assert rows.nth(plan["chosen"]).locator(".plan-chosen").count() == 1
