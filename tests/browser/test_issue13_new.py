"""Item 2 of issue 13, as the issue states it: open the finale, New, F, add waypoints.

Nothing of the finale may stay: not in a layer group, not on a canvas (a path Leaflet no longer
lists can still be painted), not in a tooltip.
"""

from __future__ import annotations

import itertools
import json
from pathlib import Path
from typing import Any

import httpx

from .helpers import click_map, open_mission, waypoints

FINALE = Path(__file__).resolve().parents[2] / "missions" / "mod-finale.mission.json"
NEW_POINTS = ((420, 300), (560, 360), (700, 300))

# Every layer on the map, by kind, and the tooltip texts hovering could show.
LAYERS = """() => { const out = {kinds: {}, tips: []}; const app = window.weedApp;
    app.map.eachLayer(l => {
      const kind = l instanceof L.CircleMarker ? 'circle' : l instanceof L.Polygon ? 'polygon'
        : l instanceof L.Polyline ? 'polyline' : l instanceof L.Marker ? 'marker'
        : l instanceof L.LayerGroup ? 'group' : l instanceof L.Renderer ? 'renderer' : 'other';
      out.kinds[kind] = (out.kinds[kind] || 0) + 1;
      const t = l.getTooltip && l.getTooltip();
      const text = t && (typeof t._content === 'function' ? t._content(l) : t.getContent());
      if (t) out.tips.push(String(text));
    });
    return out; }"""

# Painted pixels of each canvas in the map's overlay panes, given as container points, so a
# test can tell whether anything is drawn away from the new waypoints and their legs.
PAINTED = """() => { const map = window.weedApp.map;
    const mapBox = map.getContainer().getBoundingClientRect();
    const out = {};
    const panes = ['routesPane', 'routeLinesPane', 'wpNumbersPane', 'overlayPane', 'checksPane'];
    for (const name of panes) {
      const pane = map.getPane(name); if (!pane) continue;
      const pts = [];
      for (const canvas of pane.querySelectorAll('canvas')) {
        const box = canvas.getBoundingClientRect();
        if (!canvas.width || !box.width) continue;
        const sx = canvas.width / box.width, sy = canvas.height / box.height;
        const data = canvas.getContext('2d').getImageData(0, 0, canvas.width, canvas.height).data;
        for (let y = 0; y < canvas.height; y += 2) for (let x = 0; x < canvas.width; x += 2) {
          if (data[(y * canvas.width + x) * 4 + 3] > 40)
            pts.push([box.left - mapBox.left + x / sx, box.top - mapBox.top + y / sy]);
        }
      }
      out[name] = pts;
    }
    return out; }"""


def _distance_to_polyline(p: list[float], line: list[tuple[float, float]]) -> float:
    """The distance in pixels from point p to the nearest segment of line."""
    best = float("inf")
    for (ax, ay), (bx, by) in itertools.pairwise(line):
        dx, dy = bx - ax, by - ay
        t = max(0.0, min(1.0, ((p[0] - ax) * dx + (p[1] - ay) * dy) / (dx * dx + dy * dy)))
        best = min(best, ((p[0] - ax - t * dx) ** 2 + (p[1] - ay - t * dy) ** 2) ** 0.5)
    if len(line) == 1:
        best = ((p[0] - line[0][0]) ** 2 + (p[1] - line[0][1]) ** 2) ** 0.5
    return best


def test_after_new_no_finale_waypoint_stays_reappears_on_f_or_survives_adding(
    page: Any, api: httpx.Client
) -> None:
    """Item 2: after New, F and new waypoints, only the new mission is on the map."""
    finale = json.loads(FINALE.read_text())
    created = api.post("/api/missions", json=finale).json()
    open_mission(page, created["id"])
    page.wait_for_function("() => window.weedApp.routes.views.length === 3")
    before = page.evaluate(LAYERS)
    assert before["kinds"].get("circle", 0) >= 18  # the finale's waypoints are drawn

    # A finale waypoint selected in its table, as a planner looking at it would have.
    page.locator("#map").click(position={"x": 5, "y": 400})
    page.keyboard.press("2")
    page.locator(".wp-row[data-index='3'] .c-i").click()
    page.wait_for_function("() => window.weedApp.ui.selected?.i === 3")

    page.click("#btn-new")
    page.wait_for_function("() => window.weedApp.history.mission.routes[0].waypoints.length === 0")
    page.locator("#map").click(position={"x": 5, "y": 400})  # the map has the keys
    page.keyboard.press("f")
    page.keyboard.press("a")
    for x, y in NEW_POINTS:
        click_map(page, x, y)
    assert len(waypoints(page)) == len(NEW_POINTS)
    page.keyboard.press("Escape")
    page.wait_for_timeout(300)  # two frames: canvases repaint at the next animation frame

    layers = page.evaluate(LAYERS)
    assert layers["kinds"].get("circle", 0) == len(NEW_POINTS), layers["kinds"]
    assert layers["kinds"].get("polygon", 0) == 0, layers["kinds"]  # no fence, no-go, obstacle
    assert layers["kinds"].get("marker", 0) == 1, layers["kinds"]  # the start (home) alone
    # The new route's one leg chunk, and the leg from home to its first waypoint.
    assert layers["kinds"].get("polyline", 0) == 2, layers["kinds"]
    stray = [t for t in layers["tips"] if not t.startswith(("Start (home)", "Primary · #"))]
    assert stray == [], stray
    assert page.evaluate("window.weedApp.routes.views.map(v => v.markers.length)") == [3]
    assert page.evaluate("window.weedApp.numbers.drawn()") == [[0, 1], [0, 2], [0, 3]]
    for group in ("targets", "pois"):
        assert page.locator(f".{group[:-1]}-icon").count() == 0

    # Pixels: every painted pixel of the route canvases lies on the new points or their legs,
    # the first of which starts at home (the leg from home is drawn too).
    home = page.evaluate(
        """() => { const app = window.weedApp; const o = app.history.mission.origin;
                   const p = app.map.latLngToContainerPoint([o.lat, o.lon]); return [p.x, p.y]; }"""
    )
    line = [(float(home[0]), float(home[1]))] + [(float(x), float(y)) for x, y in NEW_POINTS]
    painted = page.evaluate(PAINTED)
    assert painted["routesPane"], "the new waypoints are not drawn"
    for pane, points in painted.items():
        # Numbers sit 8 px up-right of their marker and are some 10 px wide.
        far = [p for p in points if _distance_to_polyline(p, line) > 24]
        assert not far, f"{pane}: {len(far)} pixels painted away from the new route, e.g. {far[:3]}"
