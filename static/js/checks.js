// Live checks while editing: the mission is sent to /api/missions/validate (debounced) and the
// problems, warnings and the time estimate come back to the Checks tab and the map. Distances
// are also computed here at once, so the budget bar moves while the server is still thinking.

import { api } from "./api.js";
import { debounce, fmtDistance, fmtDuration, h, setChildren } from "./dom.js";
import { forServer } from "./edits.js";
import { missionRobot, routeEstimate } from "./estimate.js";
import { routeColour } from "./routes.js";

const L = window.L;
const VALIDATE_DELAY_MS = 400;
const MAX_WARNING_MARKERS = 2000;
const WAYPOINT_ITEM = /routes\[(\d+)\].*waypoints\[(\d+)\]/;
// Rings on the map: red for errors, a dashed yellow for warnings (no route uses either).
const RING_ERROR = "#d50000";
const RING_WARNING = "#f9c800";

const localCache = new WeakMap(); // route snapshot -> {key, distance_m, time_s}

/** Distance and local time of a route, computed once per route snapshot and robot numbers. */
function routeFigures(route, robot, origin) {
  const key = robot ? `${robot.conservative_speed_mps},${robot.maximum_speed_mps},${robot.max_body_accel_mps2}` : "";
  const where = origin ? `${origin.lat},${origin.lon}` : "";
  let figures = localCache.get(route);
  if (!figures || figures.key !== key || figures.where !== where) {
    figures = { key, where, ...routeEstimate(route, robot, origin) };
    localCache.set(route, figures);
  }
  return figures;
}

/**
 * Ask before simulating a mission whose checks found errors (no-go, geofence, obstacle):
 * waits for the pending validation, then true when there are none or the user says go on.
 * One question for every way of simulating (a run, a campaign).
 */
export async function confirmDespiteErrors(checks, question) {
  await checks.settle();
  const errors = checks.errors();
  if (!errors.length) return true;
  const list = errors.slice(0, 5).map((w) => `• ${w.item}: ${w.message}`).join("\n");
  const more = errors.length > 5 ? `\n… and ${errors.length - 5} more` : "";
  const s = errors.length > 1 ? "s" : "";
  return window.confirm(`This mission has ${errors.length} error${s} (see the Checks tab):\n${list}${more}\n\n${question}`);
}

export class Checks {
  /** elements: {list, estimate, badge}; onLocate(lat, lon) */
  /** renderer: a canvas without pointer events; onWarnings(Map "r/i" -> [message]) */
  constructor(map, elements, onLocate, renderer, onWarnings) {
    this.map = map;
    this.renderer = renderer;
    this.onWarnings = onWarnings;
    this.el = elements;
    this.onLocate = onLocate;
    this.layer = L.layerGroup().addTo(map);
    this.rings = new Map(); // "lat,lon" -> the warning ring drawn there
    this._listStale = false;
    this.result = null;
    this.mission = null;
    this._abort = null;
    this._seq = 0;
    this.validateSoon = debounce(() => this._validate(), VALIDATE_DELAY_MS);
    this.robotDefaults = null; // /api/config "robot": the local estimate's numbers
  }

  /** Note a new mission: update the local estimate now and validate on the server soon. */
  update(mission) {
    this.mission = mission;
    // Off screen, the estimate waits for the validation answer (its _render draws it): a
    // thousand-waypoint route made it a tenth of an edit's script time for nothing seen.
    if (!this.el.estimate.closest("[hidden]")) this._renderEstimate();
    this.validateSoon();
  }

  /** Wait for the pending validation (used before saving and by tests). */
  async settle() {
    this.validateSoon.flush();
    await this._pending;
  }

  /** The planner warnings of severity "error" in the latest answer (no-go, geofence, obstacle). */
  errors() {
    return (this.result?.warnings || []).filter((w) => w.severity === "error");
  }

  setVisible(visible) {
    if (visible) this.layer.addTo(this.map);
    else this.layer.remove();
  }

  async _validate() {
    const mission = this.mission;
    if (!mission) return;
    this._abort?.abort();
    this._abort = new AbortController();
    const seq = ++this._seq;
    const body = forServer(mission);
    this._pending = (async () => {
      try {
        const result = body.routes.length
          ? await api.validate(body, this._abort.signal)
          : { valid: false, problems: [{ item: "routes", field: "", message: "add at least one waypoint" }], warnings: [] };
        if (seq === this._seq) {
          this.result = result;
          this._render();
        }
      } catch (err) {
        if (err.name === "AbortError") return;
        if (seq === this._seq) {
          this.result = { valid: false, problems: [{ item: "", field: "", message: `checks unavailable: ${err.message}` }], warnings: [] };
          this._render();
        }
      }
    })();
    await this._pending;
  }

  _render() {
    const { problems = [], warnings = [] } = this.result || {};
    // Warnings are rings drawn under the waypoint markers on a canvas that takes no pointer
    // events: a thousand of them stay cheap and none hides a waypoint from a drag. Their text is
    // in the list and in the tooltip of the waypoint they name.
    const byWaypoint = new Map();
    const wanted = new Set();
    for (const w of warnings.slice(0, MAX_WARNING_MARKERS)) {
      // The service names the route and waypoint by index; older answers only in the text.
      const m = Number.isInteger(w.waypoint) ? [null, w.route ?? 0, w.waypoint] : WAYPOINT_ITEM.exec(w.item || "");
      if (m) {
        const key = `${m[1]}/${m[2]}`;
        byWaypoint.set(key, [...(byWaypoint.get(key) || []), w.message]);
      }
      if (Number.isFinite(w.lat) && Number.isFinite(w.lon)) wanted.add(`${w.lat},${w.lon},${w.severity === "error" ? "e" : "w"}`);
    }
    this._updateRings(wanted);
    this.onWarnings?.(byWaypoint);
    this._renderBadge(problems, warnings);
    // A thousand-entry list off screen is built when the browser is idle or the tab opens
    // (showing()), not in the frame of the edit that asked.
    this._listStale = true;
    if (!this.el.list.closest("[hidden]")) this._renderList();
    else requestIdleCallback(() => this.showing(), { timeout: 1000 });
    this._renderEstimate();
  }

  /** Bring the rings in line with the warned places: only new places get a ring, gone ones lose it. */
  _updateRings(wanted) {
    // Redrawing all rings after every answer repainted the whole canvas at 1000 warnings; an
    // edit changes one or two of them. A key is "lat,lon,e" (error) or "lat,lon,w" (warning).
    for (const [key, ring] of this.rings) {
      if (!wanted.has(key)) {
        ring.remove();
        this.rings.delete(key);
      }
    }
    for (const key of wanted) {
      if (this.rings.has(key)) continue;
      const [lat, lon] = key.split(",").slice(0, 2).map(Number);
      const error = key.endsWith(",e");
      const ring = L.circleMarker([lat, lon], { renderer: this.renderer, radius: 11, weight: 3, color: error ? RING_ERROR : RING_WARNING, dashArray: error ? null : "4 3", fill: false, interactive: false, className: error ? "error-ring" : "warning-ring" });
      this.rings.set(key, ring.addTo(this.layer));
    }
  }

  /** The checks tab opened: build the list if answers came while it was hidden. */
  showing() {
    if (this._listStale) this._renderList();
  }

  _renderList() {
    const { problems = [], warnings = [] } = this.result || {};
    this._listStale = false;
    const errors = warnings.filter((w) => w.severity === "error");
    const items = [
      ...problems.map((p) => this._entry("problem", p)),
      ...errors.map((w) => this._entry("error", w)),
      ...warnings.filter((w) => w.severity !== "error").map((w) => this._entry("warning", w)),
    ];
    setChildren(
      this.el.list,
      items.length
        ? h("ul", { class: "issues" }, items)
        : this.result?.checks_available === false
          ? h("p", { class: "ok" }, "✓ The mission is valid. (The server's planner warnings are not available.)")
          : h("p", { class: "ok" }, "✓ No problems or warnings."),
    );
  }

  _renderBadge(problems, warnings) {
    const badge = this.el.badge;
    const errors = warnings.filter((w) => w.severity === "error");
    const bad = problems.length + errors.length;
    badge.textContent = bad ? String(bad) : warnings.length ? String(warnings.length) : "";
    badge.className = `badge ${bad ? "bad" : warnings.length ? "warn" : ""}`;
    badge.title = `${problems.length} problems, ${errors.length} errors, ${warnings.length - errors.length} warnings`;
  }

  _entry(kind, p) {
    const locatable = Number.isFinite(p.lat) && Number.isFinite(p.lon);
    return h(
      "li",
      {
        class: `issue ${kind}${locatable ? " locatable" : ""}`,
        title: locatable ? "show on the map" : "",
        onclick: locatable ? () => this.onLocate(p.lat, p.lon) : null,
      },
      h("span", { class: "kind", title: kind }, kind === "warning" ? "!" : "✕"),
      h("span", { class: "where" }, [p.item, p.field].filter(Boolean).join(" · ")),
      h("span", { class: "msg" }, p.message),
    );
  }

  _renderEstimate() {
    const mission = this.mission;
    if (!mission) return;
    const server = this.result?.estimate;
    const budget = server?.budget_s ?? mission.settings?.time_budget_s ?? 3600;
    const robot = missionRobot(this.robotDefaults, mission);
    const rows = mission.routes.map((route, r) => {
      const est = server?.routes?.find((e) => e.route_id === route.id);
      const local = est ? null : routeFigures(route, robot, r === 0 ? mission.origin : null);
      const distance = est?.distance_m ?? local.distance_m;
      const time = est?.total_time_s ?? local.time_s;
      const share = time ? Math.min(1, time / budget) : 0;
      return h(
        "div",
        { class: "est-row" },
        h("span", { class: "swatch", style: { background: routeColour(r) } }),
        h("span", { class: "est-name" }, `${route.name || route.id}${r === 0 ? " (primary)" : ""}`),
        h("span", { class: "est-dist" }, fmtDistance(distance)),
        h("span", { class: `est-time${time > budget ? " over" : ""}` }, time !== undefined ? fmtDuration(time) : "…"),
        h("span", { class: "bar" }, h("span", { class: `fill${time > budget ? " over" : ""}`, style: { width: `${share * 100}%` } })),
      );
    });
    const total = server?.total_time_s;
    setChildren(
      this.el.estimate,
      h("div", { class: "est-head" }, `Budget ${fmtDuration(budget)}`, total !== undefined ? ` · estimated ${fmtDuration(total)}` : ""),
      rows,
      server ? null : h("p", { class: "hint", id: "estimate-source" }, "Times are the editor's own estimate (the planner's legs at the mission's robot speeds, plus pauses and scans); the server's planner estimate is not available."),
    );
  }
}
