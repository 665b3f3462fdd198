// The waypoint table of the route under edit. Only the rows in view exist in the DOM (fixed row
// height), so a route of 1000 waypoints scrolls and updates as fast as one of ten.

import { h, setChildren } from "./dom.js";
import { headingText, parseHeading } from "./headings.js";

const ROW_HEIGHT_PX = 30;
const OVERSCAN_ROWS = 8;

export class WaypointTable {
  /** handlers: onSelect(i), onPatch(i, patch, label), onMove(i, to), onDelete(i), onError(msg) */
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
      h("span", { class: "c-pause", title: "pause after arriving, s" }, "pause s"),
      h("span", { class: "c-head", title: "track [offset], hold DEG, spin RATE, pan AMP/PERIOD, look LAT,LON — empty: the route's heading" }, "heading"),
      h("span", { class: "c-speed", title: "cruise speed from here, m/s; empty: the route's profile" }, "m/s"),
      h("span", { class: "c-scan", title: "scan sweep in degrees (360 = full turn); empty: no scan" }, "scan °"),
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

  /** Scroll so that row i is visible. */
  reveal(i) {
    if (!this.visible) return;
    const top = i * ROW_HEIGHT_PX;
    const view = this.scroller.clientHeight;
    if (top < this.scroller.scrollTop || top + ROW_HEIGHT_PX > this.scroller.scrollTop + view) {
      this.scroller.scrollTop = Math.max(0, top - view / 2);
    }
  }

  _renderWindow() {
    const waypoints = this.route?.waypoints ?? [];
    this.spacer.style.height = `${waypoints.length * ROW_HEIGHT_PX}px`;
    const first = Math.max(0, Math.floor(this.scroller.scrollTop / ROW_HEIGHT_PX) - OVERSCAN_ROWS);
    const visible = Math.ceil((this.scroller.clientHeight || 600) / ROW_HEIGHT_PX) + 2 * OVERSCAN_ROWS;
    const last = Math.min(waypoints.length, first + visible);
    this.body.style.transform = `translateY(${first * ROW_HEIGHT_PX}px)`;
    const rows = [];
    for (let i = first; i < last; i++) rows.push(this._row(i, waypoints[i], waypoints.length));
    setChildren(this.body, rows);
  }

  _numberInput(i, value, cls, title, toPatch) {
    return h("input", {
      class: cls,
      type: "text",
      inputmode: "decimal",
      value: value ?? "",
      title,
      onchange: (e) => {
        const result = toPatch(e.target.value.trim());
        if (result.error) {
          e.target.classList.add("invalid");
          e.target.title = result.error;
          this.handlers.onError?.(`Waypoint ${i + 1}: ${result.error}`);
          return;
        }
        this.handlers.onPatch(i, result.patch, `edit waypoint ${i + 1}`);
      },
    });
  }

  _row(i, wp, count) {
    const num = (s) => Number(s);
    const row = h(
      "div",
      {
        class: `wp-row${i === this.selected ? " selected" : ""}`,
        dataset: { index: String(i) },
        onclick: (e) => {
          if (e.target.tagName !== "INPUT" && e.target.tagName !== "BUTTON") this.handlers.onSelect(i);
        },
      },
      h("span", { class: "c-i", title: wp.name || "" }, String(i + 1)),
      this._numberInput(i, wp.lat.toFixed(7), "c-lat", "latitude, degrees north", (s) =>
        Math.abs(num(s)) <= 90 && s !== "" ? { patch: { lat: num(s) } } : { error: "latitude must be -90..90" },
      ),
      this._numberInput(i, wp.lon.toFixed(7), "c-lon", "longitude, degrees east", (s) =>
        Math.abs(num(s)) <= 180 && s !== "" ? { patch: { lon: num(s) } } : { error: "longitude must be -180..180" },
      ),
      this._numberInput(i, wp.pause_s || "", "c-pause", "pause after arriving, s", (s) =>
        s === "" ? { patch: { pause_s: 0 } } : num(s) >= 0 ? { patch: { pause_s: num(s) } } : { error: "pause must be ≥ 0 s" },
      ),
      this._numberInput(i, headingText(wp.heading), "c-head", "heading from here: track [offset], hold DEG, spin RATE, pan AMP/PERIOD, look LAT,LON", (s) => {
        const parsed = parseHeading(s);
        return parsed.error ? parsed : { patch: { heading: parsed.heading } };
      }),
      this._numberInput(i, wp.speed_mps ?? "", "c-speed", "cruise speed from here, m/s", (s) =>
        s === "" ? { patch: { speed_mps: undefined } } : num(s) > 0 && num(s) <= 10 ? { patch: { speed_mps: num(s) } } : { error: "speed must be 0..10 m/s" },
      ),
      this._numberInput(i, wp.scan ? wp.scan.sweep_deg : "", "c-scan", "scan sweep, degrees (360 = full turn); empty: no scan", (s) =>
        s === ""
          ? { patch: { scan: undefined } }
          : num(s) > 0 && num(s) <= 360
            ? { patch: { scan: { rate_deg_s: 30, ...(wp.scan || {}), sweep_deg: num(s) } } }
            : { error: "scan sweep must be 0..360 degrees" },
      ),
      h(
        "span",
        { class: "c-act" },
        h("button", { class: "icon", title: "move up", disabled: i === 0, onclick: () => this.handlers.onMove(i, i - 1) }, "↑"),
        h("button", { class: "icon", title: "move down", disabled: i === count - 1, onclick: () => this.handlers.onMove(i, i + 1) }, "↓"),
        h("button", { class: "icon danger", title: "delete waypoint", onclick: () => this.handlers.onDelete(i) }, "✕"),
      ),
    );
    return row;
  }
}
