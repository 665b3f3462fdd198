"""Files in a real Chromium: upload a QGC plan, a broken file, GeoJSON download, a 412 conflict."""

from __future__ import annotations

import json
import uuid
from pathlib import Path
from typing import Any

import httpx

from .conftest import FIXTURES, small_mission
from .helpers import click_map, open_mission, waypoints


def _open(page: Any, api: httpx.Client, name: str, n: int = 3) -> str:
    """Create a mission over HTTP and open it in the page by its URL."""
    created = api.post("/api/missions", json=small_mission(name, n))
    assert created.status_code == 201, created.text
    mission_id: str = created.json()["id"]
    open_mission(page, mission_id)
    assert page.input_value("#mission-name") == name
    return mission_id


def test_upload_a_qgc_plan_opens_it_on_the_map(page: Any, api: httpx.Client) -> None:
    page.keyboard.press("5")
    page.set_input_files("#import-file", str(FIXTURES / "field-loop.plan"))
    page.locator("#import-result .ok").wait_for()
    wps = waypoints(page)
    assert [(w["lat"], w["lon"]) for w in wps] == [
        (51.1801, -2.0301),
        (51.1804, -2.0301),
        (51.1804, -2.0296),
        (51.1801, -2.0296),
    ]
    assert wps[1]["pause_s"] == 5  # LOITER-style hold from param 1
    geofence = page.evaluate("window.weedApp.history.mission.geofence")
    assert geofence is not None and len(geofence["points"]) == 4
    mission_id = page.evaluate("window.weedApp.ui.missionId")
    assert api.get(f"/api/missions/{mission_id}").status_code == 200
    # The uploaded mission is in the list and the map shows its four markers' route.
    page.locator(f"#mission-list tr[data-id='{mission_id}']").wait_for()
    assert page.locator(".legend-row").count() == 1


def test_a_broken_file_shows_what_is_wrong_where_the_user_looks(page: Any) -> None:
    page.keyboard.press("5")
    page.set_input_files("#import-file", str(FIXTURES / "broken.plan"))
    box = page.locator("#import-result .error-box")
    box.wait_for()
    text = box.inner_text()
    assert "broken.plan" in text
    assert "mission.items[1]" in text and "params" in text
    assert "7 entries" in text
    assert page.locator(".toast-error").count() >= 1
    # Nothing was opened: the editor still holds the empty new mission.
    assert page.evaluate("window.weedApp.ui.missionId") is None


def test_download_geojson_holds_the_routes_in_lon_lat_order(page: Any, api: httpx.Client) -> None:
    mission_id = _open(page, api, f"geojson {uuid.uuid4().hex[:6]}")
    page.keyboard.press("5")
    page.select_option("#export-format", "geojson")
    with page.expect_download() as info:
        page.click("#btn-export")
    download = info.value
    assert download.suggested_filename.endswith(".geojson")
    data = json.loads(Path(download.path()).read_text())
    assert data["type"] == "FeatureCollection"
    routes = [f for f in data["features"] if f["properties"].get("role") == "route"]
    assert len(routes) == 1 and routes[0]["properties"]["priority"] == 0
    expected = small_mission("x")["routes"][0]["waypoints"]
    coords = routes[0]["geometry"]["coordinates"]
    assert [(c[0], c[1]) for c in coords] == [(w["lon"], w["lat"]) for w in expected]
    page.locator("#export-note").wait_for()
    assert api.get(f"/api/missions/{mission_id}").json()["revision"] == 1  # nothing saved


def test_a_lossy_download_says_what_it_dropped(page: Any, api: httpx.Client) -> None:
    mission = small_mission("lossy")
    mission["routes"][0]["waypoints"][1]["scan"] = {"sweep_deg": 360, "rate_deg_s": 30}
    mission["world"] = {"targets": [{"id": "t1", "lat": 51.1802, "lon": -2.0299}]}
    created = api.post("/api/missions", json=mission).json()
    open_mission(page, created["id"])
    page.keyboard.press("5")
    page.select_option("#export-format", "gpx")
    with page.expect_download():
        page.click("#btn-export")
    note = page.locator("#export-note .warn-box")
    note.wait_for()
    assert "Dropped" in note.inner_text()
    assert note.locator("li").count() >= 1


def test_a_stale_save_of_unrelated_edits_is_merged_and_keeps_both(
    page: Any, api: httpx.Client
) -> None:
    mission_id = _open(page, api, "conflict")
    # Someone else saves revision 2 while the page still edits revision 1.
    current = api.get(f"/api/missions/{mission_id}")
    theirs = current.json()["mission"] | {"description": "their change"}
    saved = api.put(
        f"/api/missions/{mission_id}", json=theirs, headers={"If-Match": current.headers["etag"]}
    )
    assert saved.status_code == 200, saved.text
    page.keyboard.press("a")
    click_map(page, 300, 300)
    page.keyboard.press("Control+s")
    # Their description and my waypoint touch different things: merged and saved, no choice.
    page.locator(".toast", has_text="Merged revision 2").wait_for()
    page.wait_for_function(
        "() => /^rev 3$/.test(document.getElementById('save-state').textContent)"
    )
    stored = api.get(f"/api/missions/{mission_id}").json()
    assert stored["revision"] == 3
    assert len(stored["mission"]["routes"][0]["waypoints"]) == 4
    assert stored["mission"]["description"] == "their change"
    revisions = api.get(f"/api/missions/{mission_id}/revisions").json()
    assert [r["revision"] for r in revisions][:3] == [3, 2, 1]  # theirs is kept in the history


def test_restore_an_old_revision_from_the_files_tab(page: Any, api: httpx.Client) -> None:
    mission_id = _open(page, api, "restore", n=2)
    page.keyboard.press("a")
    click_map(page, 300, 300)
    page.keyboard.press("Control+s")
    page.wait_for_function(
        "() => /^rev 2$/.test(document.getElementById('save-state').textContent)"
    )
    page.keyboard.press("5")
    page.locator(f"#mission-list tr[data-id='{mission_id}'] button[title=revisions]").click()
    page.locator("#revisions tr", has_text="r1").locator("button").click()
    page.wait_for_function(
        "() => /^rev 3$/.test(document.getElementById('save-state').textContent)"
    )
    assert len(waypoints(page)) == 2
    assert api.get(f"/api/missions/{mission_id}").json()["revision"] == 3


def test_delete_a_mission_from_the_list(page: Any, api: httpx.Client) -> None:
    mission_id = _open(page, api, f"doomed {uuid.uuid4().hex[:6]}")
    page.keyboard.press("5")
    row = page.locator(f"#mission-list tr[data-id='{mission_id}']")
    row.wait_for()
    page.once("dialog", lambda dialog: dialog.accept())
    row.locator("button[title='delete this mission']").click()
    row.wait_for(state="detached")
    assert api.get(f"/api/missions/{mission_id}").status_code == 404
    assert page.evaluate("window.weedApp.ui.missionId") is None  # the editor left it
