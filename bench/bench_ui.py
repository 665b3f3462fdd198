"""Measure editor latency at 1000 waypoints in a real Chromium: add, insert, drag, undo.

Each latency is the time from the input event (event.timeStamp) to the next animation frame
after the edit, recorded by the page in window.__weedPerf; so it includes the history step,
the incremental layer update, the table and the canvas redraw. Target: under 50 ms. A Chrome
trace of the add and drag phases also gives the renderer's CPU time per edit, which other
processes on a busy machine inflate less than wall-clock latency, but do inflate: the same build
gave 40-43 ms per add with eight test runs on two cores and 21-23 ms on the quiet machine.

    .venv/bin/python bench/bench_ui.py [--url http://127.0.0.1:8000] [--waypoints 1000]

Without --url it starts `weed serve` on a free port with a temporary data folder. The load
average is printed with the figures: on a shared machine, other processes inflate the tails.
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))  # tests.browser_flags: how the tests start Chromium
from tests.browser_flags import CHROMIUM, CHROMIUM_ARGS  # noqa: E402


def start_server(data: str) -> tuple[subprocess.Popen[bytes], str]:
    """Start `weed serve` on a free port and wait for /api/health."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    cmd = [sys.executable, "-m", "app.cli", "serve", "--data", data, "--port", str(port)]
    proc = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    url = f"http://127.0.0.1:{port}"
    for _ in range(150):
        try:
            if httpx.get(f"{url}/api/health", timeout=1).status_code == 200:
                return proc, url
        except httpx.HTTPError:
            time.sleep(0.2)
    proc.kill()
    raise SystemExit("weed serve did not start")


def grid_mission(n: int) -> dict[str, object]:
    """A mission whose primary route snakes through n waypoints about 5 m apart."""
    lat0, lon0 = 51.18, -2.03
    cols = 40
    wps = []
    for i in range(n):
        row, col = divmod(i, cols)
        col = col if row % 2 == 0 else cols - 1 - col
        wps.append({"lat": lat0 + row * 0.000045, "lon": lon0 + col * 0.000072})
    return {
        "format": "weed-mission",
        "version": 1,
        "name": f"bench {n}",
        "origin": {"lat": lat0, "lon": lon0},
        "routes": [{"id": "primary", "name": "Primary", "waypoints": wps}],
    }


TRACE_CATEGORIES = ["devtools.timeline", "disabled-by-default-devtools.timeline"]


def renderer_cpu_ms(trace: bytes) -> float:
    """CPU time of the page's renderer process in a Chrome trace: the sum of its top-level tasks."""
    data = json.loads(trace)
    events = data["traceEvents"] if isinstance(data, dict) else data
    pids = {
        e["pid"]
        for e in events
        if e.get("ph") == "M"
        and e.get("name") == "thread_name"
        and e.get("args", {}).get("name") == "CrRendererMain"
    }
    return sum(
        e.get("tdur", 0) / 1000.0
        for e in events
        if e.get("ph") == "X" and e.get("name") == "RunTask" and e.get("pid") in pids
    )


def summarise(kind: str, values: list[float]) -> str:
    values = sorted(values)
    p95 = values[min(len(values) - 1, round(0.95 * (len(values) - 1)))]
    return (
        f"{kind:<10} n={len(values):3d}  median {statistics.median(values):6.1f} ms  "
        f"p95 {p95:6.1f} ms  max {values[-1]:6.1f} ms"
    )


def run(url: str, n: int) -> None:
    from playwright.sync_api import sync_playwright

    load_before = f"{os.getloadavg()[0]:.2f}"
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        page = browser.new_page(viewport={"width": 1400, "height": 860})
        page.goto(url + "/")
        page.wait_for_selector("body.ready")
        page.evaluate("m => window.weedApp.load(m)", grid_mission(n))
        page.wait_for_timeout(1500)  # first validation round trip
        count = page.evaluate("window.weedApp.history.mission.routes[0].waypoints.length")
        assert count == n, count
        box = page.locator("#map").bounding_box()
        page.evaluate("window.__weedPerf.length = 0")

        page.keyboard.press("2")  # the waypoint table on screen: the heavier case
        # Append waypoints by clicking empty map above the route.
        page.keyboard.press("a")
        browser.start_tracing(page=page, categories=TRACE_CATEGORIES)
        top = page.evaluate(
            """() => { const app = window.weedApp; app.select(0, null);
               const b = app.routes.bounds();
               return app.map.latLngToContainerPoint(b.getNorthWest()).y; }"""
        )
        assert top > 40, "the route must leave room above it"
        for k in range(30):
            page.mouse.click(box["x"] + 80 + 18 * k, box["y"] + top / 2 + (k % 2) * 6)
            page.wait_for_timeout(30)
        cpu_add_ms = renderer_cpu_ms(browser.stop_tracing()) / 30
        # Insert on legs: click the midpoint between two consecutive waypoints.
        for k in range(15):
            mid = page.evaluate(
                """i => { const app = window.weedApp; app.select(0, null);
                   const w = app.history.mission.routes[0].waypoints;
                   // Zoom in on the leg so it is longer than the two markers at its ends.
                   app.map.setView([(w[i].lat + w[i+1].lat) / 2, (w[i].lon + w[i+1].lon) / 2],
                                   21, { animate: false });
                   const a = app.map.latLngToContainerPoint([w[i].lat, w[i].lon]);
                   const b = app.map.latLngToContainerPoint([w[i+1].lat, w[i+1].lon]);
                   return [(a.x + b.x) / 2, (a.y + b.y) / 2]; }""",
                200 + 7 * k,
            )
            page.wait_for_timeout(50)
            page.mouse.click(box["x"] + mid[0], box["y"] + mid[1])
            page.wait_for_timeout(30)
        page.evaluate("window.weedApp.fit()")
        page.wait_for_timeout(300)
        # Drag waypoints: press on a marker, move in steps, release.
        page.keyboard.press("v")
        browser.start_tracing(page=page, categories=TRACE_CATEGORIES)
        for k in range(10):
            p = page.evaluate(
                """i => { const app = window.weedApp;
                   const w = app.history.mission.routes[0].waypoints[i];
                   const q = app.map.latLngToContainerPoint([w.lat, w.lon]);
                   return [q.x, q.y]; }""",
                300 + 20 * k,
            )
            x, y = box["x"] + p[0], box["y"] + p[1]
            page.mouse.move(x, y)
            page.mouse.down()
            for s in range(1, 11):
                page.mouse.move(x + 3 * s, y + 2 * s)
                page.wait_for_timeout(16)
            page.mouse.up()
            page.wait_for_timeout(30)
        cpu_drag_ms = renderer_cpu_ms(browser.stop_tracing()) / 10
        for _ in range(10):
            page.keyboard.press("Control+z")
            page.wait_for_timeout(30)
        for _ in range(10):
            page.keyboard.press("Control+Shift+z")
            page.wait_for_timeout(30)
        page.wait_for_timeout(200)
        perf = page.evaluate("window.__weedPerf")
        repaints = page.evaluate("window.weedApp.numbers.repaints ?? null")
        total = page.evaluate("window.weedApp.history.mission.routes[0].waypoints.length")
        browser.close()
    by_kind: dict[str, list[float]] = {}
    for entry in perf:
        by_kind.setdefault(entry["kind"], []).append(entry["ms"])
    handler: dict[str, list[float]] = {}
    for entry in perf:
        handler.setdefault(entry["kind"], []).append(entry["sync_ms"])
    print(f"load average before the run: {load_before}, after: {os.getloadavg()[0]:.2f}")
    print(f"editor latency at {n} waypoints (route now {total}), input event to next frame:")
    for kind in ("add", "insert", "drag-move", "drag", "undo", "redo"):
        if kind in by_kind:
            print("  " + summarise(kind, by_kind[kind]))
    print("of which the editor's own script (history step, layers, panels), same events:")
    for kind in ("add", "insert", "drag", "undo", "redo"):
        if kind in handler:
            print("  " + summarise(kind, handler[kind]))
    print("renderer process CPU time from a trace (less sensitive to load than latency):")
    print(f"  per added waypoint   {cpu_add_ms:6.1f} ms")
    print(f"  per drag (10 moves)  {cpu_drag_ms:6.1f} ms")
    if repaints:
        partial, full = repaints["partial"], repaints["full"]
        print(f"  waypoint numbers canvas: {partial} partial, {full} full repaints")
    every = sorted(ms for v in by_kind.values() for ms in v)
    worst = every[-1]
    p95 = every[min(len(every) - 1, round(0.95 * (len(every) - 1)))]
    print(f"all edits  n={len(every)}  p95 {p95:.1f} ms")
    print(f"  worst {worst:.1f} ms (target < 50 ms): {'OK' if worst < 50 else 'OVER'}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--url", help="a running server; default: start weed serve")
    parser.add_argument("--waypoints", type=int, default=1000)
    args = parser.parse_args()
    if args.url:
        run(args.url.rstrip("/"), args.waypoints)
        return
    with tempfile.TemporaryDirectory() as data:
        proc, url = start_server(data)
        try:
            run(url, args.waypoints)
        finally:
            proc.terminate()
            proc.wait(timeout=10)


if __name__ == "__main__":
    main()
