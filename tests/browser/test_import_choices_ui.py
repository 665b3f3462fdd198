"""The upload's choices in a real Chromium: points of interest, a geofence, merging into a mission.

The files are other tools' test data (``tests/data/formats/sourced``, see its ``SOURCES.md``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import httpx
import pytest

from .conftest import small_mission
from .helpers import open_mission

SOURCED = Path(__file__).resolve().parents[1] / "data" / "formats" / "sourced"
RING = [  # PolygonGood.kml's ring (lat, lon), as the file writes it, without the closing point
    {"lat": 47.65965281788451, "lon": -122.1059149362712},
    {"lat": 47.66002598220988, "lon": -122.1044593196253},
    {"lat": 47.66034166158975, "lon": -122.1047336695092},
    {"lat": 47.6599810708829, "lon": -122.1061470943783},
]

pytestmark = pytest.mark.browser


def test_points_only_file_kept_as_points_of_interest_when_chosen(page: Any) -> None:
    page.keyboard.press("5")
    page.select_option("#import-points", "poi")
    page.set_input_files("#import-file", str(SOURCED / "togeojson" / "wpt.gpx"))
    page.locator("#import-changes").wait_for()
    assert "40 waypoints kept as points of interest" in page.locator("#import-changes").inner_text()
    mission = page.evaluate("window.weedApp.history.mission")
    assert len(mission["points_of_interest"]) == 40
    first = mission["points_of_interest"][0]
    assert (first["lat"], first["lon"]) == (51.197953, 6.679844)
    assert page.input_value("#mission-name") == "wpt"


def test_polygon_file_merged_into_the_mission_under_edit(page: Any, api: httpx.Client) -> None:
    created = api.post("/api/missions", json=small_mission("fields", 3))
    assert created.status_code == 201, created.text
    ident = created.json()["id"]
    open_mission(page, ident)
    before = page.evaluate("window.weedApp.history.mission")
    page.keyboard.press("5")
    page.select_option("#import-polygons", "geofence")
    page.select_option("#import-into", "current")
    page.set_input_files("#import-file", str(SOURCED / "qgroundcontrol" / "PolygonGood.kml"))
    page.locator("#import-changes").wait_for()
    assert (
        "merged into mission 'fields': the geofence" in page.locator("#import-changes").inner_text()
    )
    assert page.locator("#import-result .ok").inner_text().startswith("✓ Merged PolygonGood.kml")
    mission = page.evaluate("window.weedApp.history.mission")
    assert mission["routes"] == before["routes"] and mission["name"] == "fields"
    assert mission["geofence"]["points"] == RING
    assert page.evaluate("window.weedApp.ui.missionId") == ident
    stored = api.get(f"/api/missions/{ident}").json()
    assert stored["revision"] == 2 and stored["mission"]["geofence"]["points"] == RING
