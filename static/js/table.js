// The waypoint table of the route under edit. Only the rows in view exist in the DOM (fixed row
// height), so a route of 1000 waypoints scrolls and updates as fast as one of ten.

import { fmtDistance, fmtDuration, h } from "./dom.js";
import { headingText, parseHeading } from "./headings.js";
import { fmtBearing } from "./legs.js";

const ROW_HEIGHT_PX = 30;
const LEG_TITLE = "the leg that arrives here: length, compass bearing, drive time (the primary's first leg starts at home)";
const OVERSCAN_ROWS = 4;

export class WaypointTable {
  /**
   * handlers: onSelect(i, event), onPatch(i, patch, label), onMove(i, to), onDelete(i),
   * onError(msg), legs(route, from, to) -> the legs arriving at waypoints from..to-1 (legs.js)
   */
  constructor(container, handlers) {
    this.handlers = handlers;
    this.route = null;
    this.selected = -1;
    this.scroller = h("div", { class: "wp-scroll", onscroll: () => this._renderWindow() });
    this.spacer = h("div", { class: "wp-spacer" });
    this.body = h("div", { class: "wp-rows" });
    this.spacer.append(this.body);
    this.scroller.append(this.spacer);
    const head = h(
      "div",
      { class: "wp-row wp-head" },
      h("span", { class: "c-i" }, "#"),
      h("span", { class: "c-lat" }, "lat"),
      h("span", { class: "c-lon" }, "lon"),
      h("span", { class: "c-pause", title: "pause after arriving, s" }, "pause"),
      h("span", { class: "c-head", title: "track [offset], hold DEG, spin RATE, pan AMP/PERIOD, look LAT,LON — empty: the route's heading" }, "heading"),
      h("span", { class: "c-speed", title: "cruise speed from here, m/s; empty: the route's profile" }, "m/s"),
      h("span", { class: "c-scan", title: "scan sweep in degrees (360 = full turn); empty: no scan" }, "scan°"),
      h("span", { class: "c-leg", title: LEG_TITLE }, "leg"),
      h("span", { class: "c-act" }, ""),
    );
    container.append(head, this.scroller);
  }

  /** Show route (or null); selected is the selected waypoint index or -1. */
  update(route, selected) {
    const changed = route !== this.route || selected !== this.selected;
    this.route = route;
    this.selected = selected;
    if (changed) this._schedule();
  }

  /** Render only while the table is on screen; showing it again renders the latest state. */
  setVisible(visible) {
    this.visible = visible;
    if (visible) this._renderWindow();
  }

  // Several edits in one event (add, then select) cost one render, in the next frame.
  _schedule() {
    if (!this.visible || this._frame) return;
    this._frame = requestAnimationFrame(() => {
      this._frame = null;
      this._renderWindow();
    });
  }

  /** Scroll so that row i is visible (in the next frame, with the render: one layout). */
  reveal(i) {
    if (!this.visible) return;
    this._revealIndex = i;
    this._frame ??= requestAnimationFrame(() => {
      this._frame = null;
      this._renderWindow();
    });
  }

  _renderWindow() {
    const waypoints = this.route?.waypoints ?? [];
    if (this._revealIndex !== undefined) {
      const top = this._revealIndex * ROW_HEIGHT_PX;
      const view = this.scroller.clientHeight;
      this._revealIndex = undefined;
      if (top < this.scroller.scrollTop || top + ROW_HEIGHT_PX > this.scroller.scrollTop + view) {
        this.spacer.style.height = `${waypoints.length * ROW_HEIGHT_PX}px`;
        this.scroller.scrollTop = Math.max(0, top - view / 2);
      }
    }
    this.spacer.style.height = `${waypoints.length * ROW_HEIGHT_PX}px`;
    const first = Math.max(0, Math.floor(this.scroller.scrollTop / ROW_HEIGHT_PX) - OVERSCAN_ROWS);
    const visible = Math.ceil((this.scroller.clientHeight || 600) / ROW_HEIGHT_PX) + 2 * OVERSCAN_ROWS;
    const last = Math.min(waypoints.length, first + visible);
    // Rows are keyed by the waypoint they show (edits keep unchanged waypoints' objects): a
    // scroll by one row refills one row and moves one element, an insert renumbers the rows
    // below without rewriting their inputs. Rows that leave the window are detached for reuse.
    this.rows ??= [];
    this.spare ??= [];
    const byWp = new Map();
    for (const row of this.rows) if (row.wp && !byWp.has(row.wp)) byWp.set(row.wp, row);
    const ordered = new Array(last - first).fill(null);
    for (let i = first; i < last; i++) {
      const row = byWp.get(waypoints[i]);
      if (row) {
        ordered[i - first] = row;
        byWp.delete(waypoints[i]);
      }
    }
    // A row whose value was refused (wp reset) keeps its place: detaching it would drop focus.
    for (const row of this.rows) {
      const k = row.index - first;
      if (!row.wp && k >= 0 && k < ordered.length && !ordered[k]) ordered[k] = row;
    }
    const kept = new Set(ordered.filter(Boolean));
    for (const row of this.rows) {
      if (kept.has(row)) continue;
      row.el.remove();
      row.wp = null;
      this.spare.push(row);
    }
    const legs = this.route && this.handlers.legs ? this.handlers.legs(this.route, first, last) : [];
    for (let k = 0; k < ordered.length; k++) {
      ordered[k] ??= this.spare.pop() ?? this._createRow();
      this._fillRow(ordered[k], first + k, waypoints[first + k], waypoints.length);
      this._fillLeg(ordered[k], legs[k]);
    }
    this._arrange(ordered);
    this.rows = ordered;
  }

  /** Put the row elements in order with the fewest DOM moves (those off a longest run in order). */
  _arrange(ordered) {
    const position = new Map([...this.body.children].map((el, k) => [el, k]));
    const seq = ordered.map((row) => position.get(row.el) ?? -1);
    const stay = longestIncreasing(seq);
    let next = null;
    for (let k = ordered.length - 1; k >= 0; k--) {
      const el = ordered[k].el;
      if (!stay.has(k)) this.body.insertBefore(el, next);
      next = el;
    }
  }

  _createRow() {
    const row = { index: -1, wp: null, inputs: {} };
    const input = (key, cls, title, toPatch) => {
      const el = h("input", {
        class: cls,
        type: "text",
        inputmode: "decimal",
        title,
        onchange: (e) => {
          const i = row.index;
          const result = toPatch(e.target.value.trim(), this.route.waypoints[i]);
          if (result.error) {
            // The refused text goes: the cell shows the stored value again, marked, with the
            // reason in its title and a toast (a cell keeping "abc" looked like it was taken).
            e.target.value = cellText(this.route.waypoints[i], key);
            e.target.classList.add("invalid");
            e.target.title = `${result.error} (kept ${e.target.value || "empty"})`;
            row.wp = null; // the next redraw (an undo, any edit) clears the mark
            this.handlers.onError?.(`Waypoint ${i + 1}: ${result.error}`);
            return;
          }
          e.target.classList.remove("invalid");
          e.target.title = title;
          this.handlers.onPatch(i, result.patch, `edit waypoint ${i + 1}`);
        },
      });
      row.inputs[key] = el;
      return el;
    };
    const num = (v) => Number(v);
    row.label = h("span", { class: "c-i" });
    row.legTop = h("span", {});
    row.legBottom = h("span", {});
    row.leg = h("span", { class: "c-leg" }, row.legTop, row.legBottom);
    row.up = h("button", { class: "icon", title: "move up", onclick: () => this.handlers.onMove(row.index, row.index - 1) }, "↑");
    row.down = h("button", { class: "icon", title: "move down", onclick: () => this.handlers.onMove(row.index, row.index + 1) }, "↓");
    row.el = h(
      "div",
      {
        class: "wp-row",
        onclick: (e) => {
          if (e.target.tagName !== "INPUT" && e.target.tagName !== "BUTTON") this.handlers.onSelect(row.index, e);
        },
      },
      row.label,
      input("lat", "c-lat", "latitude, degrees north", (v) =>
        v !== "" && Math.abs(num(v)) <= 90 ? { patch: { lat: num(v) } } : { error: "latitude must be -90..90" },
      ),
      input("lon", "c-lon", "longitude, degrees east", (v) =>
        v !== "" && Math.abs(num(v)) <= 180 ? { patch: { lon: num(v) } } : { error: "longitude must be -180..180" },
      ),
      input("pause", "c-pause", "pause after arriving, s", (v) =>
        v === "" ? { patch: { pause_s: 0 } } : num(v) >= 0 ? { patch: { pause_s: num(v) } } : { error: "pause must be ≥ 0 s" },
      ),
      input("heading", "c-head", "heading from here: track [offset], hold DEG, spin RATE, pan AMP/PERIOD, look LAT,LON; empty: the route's", (v) => {
        const parsed = parseHeading(v);
        return parsed.error ? parsed : { patch: { heading: parsed.heading } };
      }),
      input("speed", "c-speed", "cruise speed from here, m/s; empty: the route's profile", (v) =>
        v === ""
          ? { patch: { speed_mps: undefined } }
          : num(v) > 0 && num(v) <= 10
            ? { patch: { speed_mps: num(v) } }
            : { error: "speed must be 0..10 m/s" },
      ),
      input("scan", "c-scan", "scan sweep, degrees (360 = full turn); empty: no scan", (v, wp) =>
        v === ""
          ? { patch: { scan: undefined } }
          : num(v) > 0 && num(v) <= 360
            ? { patch: { scan: { rate_deg_s: 30, ...(wp.scan || {}), sweep_deg: num(v) } } }
            : { error: "scan sweep must be 0..360 degrees" },
      ),
      row.leg,
      h("span", { class: "c-act" }, row.up, row.down, h("button", { class: "icon danger", title: "delete waypoint", onclick: () => this.handlers.onDelete(row.index) }, "✕")),
    );
    return row;
  }

  /** The leg arriving at the row's waypoint: length and bearing over its drive time. */
  _fillLeg(row, leg) {
    const top = leg ? `${fmtDistance(leg.distance_m)} ${fmtBearing(leg.bearing_deg)}` : "";
    const bottom = leg && leg.time_s !== undefined ? fmtDuration(leg.time_s) : "";
    if (row.legTop.textContent !== top) row.legTop.textContent = top;
    if (row.legBottom.textContent !== bottom) row.legBottom.textContent = bottom;
  }

  /** Mark the rows of waypoints in a multiple selection (a Set of indices, or null). */
  setMarked(marked) {
    this.marked = marked;
    for (const row of this.rows ?? []) row.el.classList.toggle("marked", Boolean(marked?.has(row.index)));
  }

  _fillRow(row, i, wp, count) {
    const selected = i === this.selected;
    row.el.classList.toggle("marked", Boolean(this.marked?.has(i)));
    if (row.index !== i || row.selected !== selected || row.count !== count) {
      row.index = i;
      row.selected = selected;
      row.count = count;
      row.el.dataset.index = String(i);
      // Each row sits at its own offset: a row that leaves or joins the window moves no other
      // row, so a scroll repaints the one row that changed, not the whole table.
      row.el.style.transform = `translateY(${i * ROW_HEIGHT_PX}px)`;
      row.el.classList.toggle("selected", selected);
      row.label.textContent = String(i + 1);
      row.up.disabled = i === 0;
      row.down.disabled = i === count - 1;
    }
    if (row.wp === wp) return;
    row.wp = wp;
    row.label.title = wp.name || "";
    for (const key of CELLS) {
      const el = row.inputs[key];
      const value = cellText(wp, key);
      if (el.value !== value && document.activeElement !== el) el.value = value;
      el.classList.remove("invalid");
    }
  }
}

const CELLS = ["lat", "lon", "pause", "heading", "speed", "scan"];

/** The text a cell shows for a waypoint's stored value. */
function cellText(wp, key) {
  switch (key) {
    case "lat":
      return wp.lat.toFixed(7);
    case "lon":
      return wp.lon.toFixed(7);
    case "pause":
      return wp.pause_s ? String(wp.pause_s) : "";
    case "heading":
      return headingText(wp.heading);
    case "speed":
      return wp.speed_mps ? String(wp.speed_mps) : "";
    default:
      return wp.scan ? String(wp.scan.sweep_deg) : "";
  }
}

/** Indices of a longest strictly increasing subsequence of seq, ignoring entries below 0. */
function longestIncreasing(seq) {
  const tails = []; // tails[l]: index in seq of the smallest tail of an increasing run of length l+1
  const prev = new Array(seq.length).fill(-1);
  for (let k = 0; k < seq.length; k++) {
    if (seq[k] < 0) continue;
    let lo = 0;
    let hi = tails.length;
    while (lo < hi) {
      const mid = (lo + hi) >> 1;
      if (seq[tails[mid]] < seq[k]) lo = mid + 1;
      else hi = mid;
    }
    if (lo > 0) prev[k] = tails[lo - 1];
    tails[lo] = k;
  }
  const out = new Set();
  for (let k = tails.at(-1) ?? -1; k >= 0; k = prev[k]) out.add(k);
  return out;
}
