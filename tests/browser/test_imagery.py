"""Offline imagery and place search in a real Chromium: packs drawn, switched, offline only."""

from __future__ import annotations

import io
import uuid
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
from PIL import Image
from pyproj import Transformer
from tilepack_util import make_mbtiles, make_pmtiles

FARM = (30, 120, 30)  # MBTiles pack colours: red 30, green from 120
SURVEY = (200, 40, 40)  # PMTiles pack: red 200


@pytest.fixture
def watched(browser: Any, base_url: str) -> Iterator[tuple[Any, list[str]]]:
    """A page on the app that records every URL it requests, from the first one."""
    context = browser.new_context(viewport={"width": 1400, "height": 860})
    urls: list[str] = []
    context.on("request", lambda req: urls.append(req.url))
    page = context.new_page()
    errors: list[str] = []
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    page.set_default_timeout(30_000)  # a loaded 2-core machine: tiles and fades are slow
    page.goto(base_url + "/")
    page.wait_for_selector("body.ready")
    yield page, urls
    context.close()
    assert not errors, f"script errors in the page: {errors}"


def _map_pixels(page: Any) -> list[tuple[int, int, int]]:
    """Colours of a few points of the map away from controls and the origin mark."""
    # Leaflet fades tiles in over 200 ms: wait until every drawn tile and its layer are fully
    # opaque. The pane is taken from the map itself (Leaflet names it "leaflet-imagery-pane"):
    # a selector that matches nothing would make this wait pass at once, and the screenshot
    # would catch the tiles half faded, blended with the light background under them.
    page.wait_for_function(
        """() => { const pane = window.weedApp.map.getPane('imageryPane');
                   const tiles = [...pane.querySelectorAll('img.leaflet-tile')];
                   const layers = [...pane.querySelectorAll('.leaflet-layer')];
                   const opaque = el => getComputedStyle(el).opacity === '1';
                   return (tiles.length === 0 || tiles.some(t => t.complete))
                     && [...tiles, ...layers].every(opaque); }"""
    )
    shot = Image.open(io.BytesIO(page.locator("#map").screenshot())).convert("RGB")
    w, ht = shot.size
    colours = []
    for fx, fy in ((0.3, 0.6), (0.6, 0.3), (0.2, 0.8)):
        # The commonest colour of a 24 px patch: the metric grid's lines cross the imagery.
        x, y = int(w * fx), int(ht * fy)
        patch = shot.crop((x, y, x + 24, y + 24)).getcolors(24 * 24) or []
        colours.append(max(patch)[1])
    return colours


def _loaded_tiles(page: Any, pack: str) -> list[str]:
    sources: list[str] = page.evaluate(
        """name => [...document.querySelectorAll(`.basemap-${name} img.leaflet-tile-loaded`)]
                   .filter(img => img.naturalWidth === 256).map(img => img.src)""",
        pack,
    )
    return sources


def _only_own_urls(urls: list[str], base_url: str) -> None:
    foreign = [u for u in urls if not u.startswith((base_url + "/", "data:", "blob:"))]
    assert not foreign, f"the page asked outside the app: {foreign[:5]}"


def test_uploaded_pack_is_drawn_from_the_app_and_nothing_else_is_asked(
    watched: tuple[Any, list[str]], base_url: str, tmp_path: Path
) -> None:
    page, urls = watched
    assert page.input_value("#basemap-select") == ""  # no pack yet: the metric grid alone
    name = f"farm-{uuid.uuid4().hex[:6]}"
    pack = tmp_path / f"{name}.mbtiles"
    make_mbtiles(pack, FARM, name="Farm ortho")
    page.set_input_files("#basemap-upload", str(pack))
    page.wait_for_function(f"() => document.getElementById('basemap-select').value === {name!r}")
    page.wait_for_function(
        "n => document.querySelectorAll(`.basemap-${n} img.leaflet-tile-loaded`).length >= 4",
        arg=name,
    )
    sources = _loaded_tiles(page, name)
    assert sources and all(s.startswith(f"{base_url}/tiles/{name}/17/") for s in sources)
    for r, g, b in _map_pixels(page):
        assert abs(r - FARM[0]) <= 3 and g >= 115 and b >= 25, (r, g, b)
    assert "Farm ortho imagery (test)" in page.inner_text(".leaflet-control-attribution")
    _only_own_urls(urls, base_url)


def test_switch_between_packs_and_back_to_the_grid(
    watched: tuple[Any, list[str]], api: httpx.Client, base_url: str, tmp_path: Path
) -> None:
    page, urls = watched
    names = []
    for maker, colour, ext in ((make_mbtiles, FARM, "mbtiles"), (make_pmtiles, SURVEY, "pmtiles")):
        path = tmp_path / f"sw-{uuid.uuid4().hex[:6]}.{ext}"
        maker(path, colour)
        r = api.post("/api/tiles", files={"file": (path.name, path.read_bytes())})
        assert r.status_code == 201, r.text
        names.append(r.json()["name"])
    page.reload()
    page.wait_for_selector("body.ready")
    farm, survey = names
    page.select_option("#basemap-select", survey)
    page.wait_for_function(
        "n => document.querySelectorAll(`.basemap-${n} img.leaflet-tile-loaded`).length >= 4",
        arg=survey,
    )
    assert _loaded_tiles(page, survey)
    assert page.locator(f".basemap-{farm}").count() == 0
    for r, _g, _b in _map_pixels(page):
        assert abs(r - SURVEY[0]) <= 3
    assert "imagery (test)" in page.inner_text(".leaflet-control-attribution")

    page.select_option("#basemap-select", farm)
    page.wait_for_function(
        "n => document.querySelectorAll(`.basemap-${n} img.leaflet-tile-loaded`).length >= 4",
        arg=farm,
    )
    assert page.locator(f".basemap-{survey}").count() == 0
    # The choice is kept for the next visit.
    page.reload()
    page.wait_for_selector("body.ready")
    assert page.input_value("#basemap-select") == farm

    page.select_option("#basemap-select", "")
    assert page.locator(".leaflet-tile-pane img").count() == 0
    for r, _g, _b in _map_pixels(page):
        assert r > 150  # the light grid background, not a tile
    _only_own_urls(urls, base_url)


def test_refused_pack_upload_shows_the_reason(
    watched: tuple[Any, list[str]], tmp_path: Path
) -> None:
    page, _ = watched
    bad = tmp_path / "holiday.mbtiles"
    bad.write_text("not a pack")
    page.set_input_files("#basemap-upload", str(bad))
    toast = page.locator(".toast-error", has_text="holiday.mbtiles")
    toast.wait_for()
    assert "neither an MBTiles (SQLite) nor a PMTiles file" in toast.inner_text()
    assert page.input_value("#basemap-select") == ""
    # "Uploading holiday.mbtiles…" goes with the answer: it stayed for 4 s beside the refusal
    assert page.locator(".toast", has_text="Uploading").count() == 0


def test_place_search_centres_the_map_and_moves_the_origin(watched: tuple[Any, list[str]]) -> None:
    page, _ = watched
    lon, lat = Transformer.from_crs(32630, 4326, always_xy=True).transform(585000, 5670000)
    page.fill("#place-input", "30U 585000 5670000")
    page.press("#place-input", "Enter")
    page.wait_for_function("() => /UTM/.test(document.getElementById('place-message').textContent)")
    centre = page.evaluate(
        "(() => { const c = window.weedApp.map.getCenter(); return [c.lat, c.lng]; })()"
    )
    assert centre == pytest.approx([lat, lon], abs=1e-6)
    origin_before = page.evaluate("window.weedApp.history.mission.origin")

    page.fill("#place-input", "52°12'36\"N 0°07'12\"E")
    page.click("#place-origin")
    page.wait_for_function("() => window.weedApp.history.mission.origin.lat === 52.21")
    origin = page.evaluate("window.weedApp.history.mission.origin")
    assert origin["lon"] == pytest.approx(0.12) and origin != origin_before
    centre = page.evaluate(
        "(() => { const c = window.weedApp.map.getCenter(); return [c.lat, c.lng]; })()"
    )
    assert centre == pytest.approx([52.21, 0.12], abs=1e-6)
    # One undo step puts the origin back.
    page.locator("#map").click(position={"x": 700, "y": 700})
    page.keyboard.press("Control+z")
    assert page.evaluate("window.weedApp.history.mission.origin") == origin_before

    page.fill("#place-input", "Salisbury Plain")
    page.press("#place-input", "Enter")
    message = page.locator("#place-message.error")
    message.wait_for()
    assert "holds no coordinates" in message.inner_text()
