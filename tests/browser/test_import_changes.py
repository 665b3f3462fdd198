"""Import from other tools in a real Chromium: the change list, points of interest, scan stops."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from .helpers import waypoints

FOREIGN = Path(__file__).resolve().parents[1] / "data" / "formats" / "foreign"

pytestmark = pytest.mark.browser


def test_gpx_import_lists_changes_and_a_far_waypoint_becomes_a_stop_on_request(page: Any) -> None:
    page.keyboard.press("5")
    page.set_input_files("#import-file", str(FOREIGN / "gpxpy-far-waypoints.gpx"))
    box = page.locator("#import-changes")
    box.wait_for()
    items = box.locator("li").all_inner_texts()
    assert len(items) == 3
    assert items[0].startswith("wpt[0] interpreted: kept as a point of interest")
    assert "12.2 km" in items[0]
    before = waypoints(page)
    assert len(before) == 7 and all(w.get("name") != "summit" for w in before)
    marker = page.locator(".poi-icon [data-poi='summit']")
    marker.wait_for()
    marker.click()
    page.locator(".poi-make-stop").click()
    after = waypoints(page)
    assert len(after) == 8
    (summit,) = [w for w in after if w.get("name") == "summit"]
    assert (summit["lat"], summit["lon"]) == (51.294, -2.03)
    assert summit["scan"]["sweep_deg"] == 360
    # inserted into its nearest leg: the one that starts at the far "look" scan stop
    assert after[after.index(summit) - 1]["name"] == "look"
    assert page.evaluate("window.weedApp.history.mission.points_of_interest") == []
    assert page.locator(".poi-icon").count() == 0


def test_polygon_choice_at_import_makes_foreign_polygons_nogo_areas(page: Any) -> None:
    page.keyboard.press("5")
    page.select_option("#import-polygons", "nogo")
    page.set_input_files("#import-file", str(FOREIGN / "geometry-collection.geojson"))
    page.locator("#import-changes").wait_for()
    text = page.locator("#import-changes").inner_text()
    assert "Polygon without a role taken as a no-go area" in text
    mission = page.evaluate("window.weedApp.history.mission")
    assert len(mission["nogo"]) == 1 and mission["obstacles"] == []
    assert mission["nogo"][0]["points"][0] == {"lat": 51.1805, "lon": -2.028}
