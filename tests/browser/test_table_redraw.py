"""Issue 13 item 10: the waypoint table redraws only the rows that changed."""

from __future__ import annotations

import itertools
from typing import Any

from .conftest import small_mission
from .helpers import click_map

# The rows (by data-index after the change) whose DOM changed while fn ran, seen by a
# MutationObserver on the table body: a rewritten label, index or position shows there.
TOUCHED = """async (scrollBy) => {
    const body = document.querySelector('.wp-rows');
    const touched = new Set();
    const obs = new MutationObserver(records => { for (const r of records) {
        // A row moved in the body is a childList record of the body: count the row.
        const els = r.target === body ? [...r.addedNodes, ...r.removedNodes]
          : [r.target.nodeType === 1 ? r.target : r.target.parentElement];
        for (const el of els) touched.add(el.closest('.wp-row') ?? el);
    } });
    obs.observe(body, { subtree: true, childList: true, attributes: true, characterData: true });
    document.querySelector('.wp-scroll').scrollTop += scrollBy;
    await new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)));
    obs.takeRecords().forEach(() => {});
    obs.disconnect();
    return [...touched].map(el => el.dataset?.index ?? el.className);
}"""

VISIBLE = """() => [...document.querySelectorAll('.wp-rows .wp-row')].map(row => [
    Number(row.dataset.index), row.querySelector('.c-i').textContent,
    row.querySelector('input.c-lat').value, row.getBoundingClientRect().top])"""


def test_scrolling_the_table_by_a_row_rewrites_one_row_and_keeps_the_order(page: Any) -> None:
    mission = small_mission("long table", 1000)
    page.evaluate("m => window.weedApp.load(m)", mission)
    page.keyboard.press("2")
    page.locator(".wp-row[data-index='0']").wait_for()
    page.evaluate(TOUCHED, 6000)  # into the middle, away from the overscan at the top
    for step in (30, 30, -30, 90):
        touched = page.evaluate(TOUCHED, step)
        # A step of n rows changes n rows (the one that left becomes the one that came in).
        assert 1 <= len(touched) <= abs(step) // 30, (step, touched)
    rows = page.evaluate(VISIBLE)
    indices = [r[0] for r in rows]
    assert indices == list(range(indices[0], indices[0] + len(indices))), indices
    waypoints = mission["routes"][0]["waypoints"]
    for i, label, lat, _top in rows:
        assert label == str(i + 1) and float(lat) == round(waypoints[i]["lat"], 7)
    tops = [r[3] for r in rows]
    assert all(b - a == 30 for a, b in itertools.pairwise(tops)), tops


NUMBERS_PIXELS = """() => { const c = document.querySelector('canvas.wp-numbers');
    const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let h = 0, n = 0;
    for (let k = 3; k < d.length; k += 4) if (d[k]) { n++; h = (h * 31 + k + d[k]) % 1000000007; }
    return [n, h]; }"""
FULL_REDRAW = """() => new Promise(done => { const numbers = window.weedApp.numbers;
    numbers._viewKey = null; numbers.redraw(); requestAnimationFrame(() => done()); })"""


def test_waypoint_numbers_repainted_in_part_match_a_full_redraw(page: Any) -> None:
    """Edits repaint only the numbers that changed; the canvas must equal a full repaint."""
    page.evaluate("m => window.weedApp.load(m)", small_mission("numbers", 40))
    page.wait_for_timeout(300)
    page.evaluate("window.weedApp.select(0, 37)")
    page.keyboard.press("Delete")  # numbers 38-40 shift by one
    page.keyboard.press("Control+z")
    page.keyboard.press("Delete")
    page.keyboard.press("a")
    page.wait_for_timeout(200)
    before = page.evaluate("({...window.weedApp.numbers.repaints})")
    for k in range(3):
        click_map(page, 300 + 60 * k, 150)
    page.wait_for_timeout(200)
    after = page.evaluate("({...window.weedApp.numbers.repaints})")
    # Each add repainted only its new number's box, in a view that did not move.
    assert after["full"] == before["full"] and after["partial"] >= before["partial"] + 3, after
    partial = page.evaluate(NUMBERS_PIXELS)
    assert partial[0] > 500, "numbers are drawn"
    page.evaluate(FULL_REDRAW)
    page.wait_for_timeout(100)
    assert page.evaluate(NUMBERS_PIXELS) == partial
