// The plan comparison of a run (GET /api/runs/{id}/comparison): cross-track error, time per
// leg, stops and the zig-zag index, and optionally the same beside a second run of the mission
// (a real run beside its simulation), with where the first left the second's track.

import { api } from "./api.js";
import { fmt, h, setChildren } from "./dom.js";
import { runStateText } from "./outcome.js";

const m = (v, d = 2) => (v === null || v === undefined ? "—" : `${fmt(v, d)} m`);
const s = (v) => (v === null || v === undefined ? "—" : `${fmt(v, 1)} s`);
const deg = (v) => (v === null || v === undefined ? "—" : `${fmt(v, 1)}°`);

const routeName = (r) => r.name || r.id || String(r.index);

// "Reached" is the robot's own judgement (the executive's waypoint_reached events, on its
// estimate) when the log has them, else within the arrival radius on the logged track; the
// other count is named beside it, so the comparison never contradicts the run's Result.
function reachedRow(c) {
  const stretches = c.stretches?.length ? c.stretches : [{ route: c.route, waypoints: c.waypoints, waypoints_reached: c.waypoints_reached, first_waypoint: 1 }];
  const parts = stretches.map((st) => `${routeName(st.route)}${st.first_waypoint > 1 ? ` (from waypoint ${st.first_waypoint})` : ""} · ${st.waypoints_reached}/${st.waypoints}`);
  const how = c.reached_by === "executive"
    ? `reached as the robot judged on its estimate; ${c.waypoints_reached_on_track} within ${fmt(c.waypoint_radius_m, 0)} m on the true track`
    : `reached within ${fmt(c.waypoint_radius_m, 0)} m on the logged track`;
  return ["waypoints", h("span", {}, parts.join(" → "), h("span", { class: "hint" }, ` (${how})`))];
}

function summaryRows(c) {
  const x = c.cross_track_m;
  return [
    reachedRow(c),
    ["cross-track error", `mean ${m(x.mean)} · p95 ${m(x.p95)} · max ${m(x.max)}`],
    ["zig-zag", `${deg(c.zigzag.index_deg)} RMS course error · ${c.zigzag.crossings_per_100m ?? "—"} crossings / 100 m`],
    ["stops", `${c.stops.count} (${s(c.stops.total_s)})`],
    ["driven / planned", `${m(c.distance_m, 0)} / ${m(c.planned_m, 0)}`],
  ];
}

function legTable(c) {
  const multi = (c.stretches?.length ?? 1) > 1;
  return h("table", { class: "list compare-legs" },
    h("thead", {}, h("tr", {}, ["leg", "waypoints", "length", "time", "xte mean", "xte max", "zig-zag"].map((t) => h("th", {}, t)))),
    h("tbody", {}, c.legs.map((leg) => h("tr", { dataset: { route: leg.route ?? "" } },
      h("td", {}, String(leg.number ?? "")),
      // Waypoints numbered from 1, as on the map; the route named when the run switched.
      h("td", {}, `${multi ? `${leg.route}: ` : ""}${leg.from === "origin" ? "home" : leg.from} → ${leg.to}`),
      h("td", {}, m(leg.length_m, 1)),
      // The leg the run ended on: its figures over the part driven, and no time.
      h("td", { title: leg.unfinished ? "the run ended on this leg" : "" }, leg.unfinished ? "unfinished" : s(leg.time_s)),
      h("td", {}, m(leg.cross_track_m.mean)),
      h("td", {}, m(leg.cross_track_m.max)),
      h("td", {}, deg(leg.zigzag_deg)),
    ))));
}

function block(c, title) {
  return h("div", { class: "compare-run" }, title ? h("h3", {}, title) : null,
    h("table", { class: "kv" }, h("tbody", {}, summaryRows(c).map(([k, v]) => h("tr", { dataset: { row: k } }, h("th", {}, k), h("td", {}, v))))),
    legTable(c));
}

/* global L */

export class ComparePanel {
  constructor(map) {
    this.map = map;
    this.el = h("div", { id: "run-compare", class: "run-compare" });
    this.layer = map ? L.layerGroup() : null; // the other run's track and where they part
  }

  clear() {
    this.shownId = null;
    setChildren(this.el);
    this.layer?.clearLayers();
    this.layer?.remove();
  }

  /** Draw the other run's track (dashed) and the point where this run departs from it. */
  async _drawOther(otherId, departs) {
    if (!this.layer) return;
    this.layer.clearLayers();
    const shown = this.shownId;
    try {
      const fc = await api.trajectory(otherId);
      if (this.shownId !== shown) return; // another run is shown now
      const track = (fc.features || []).filter((f) => f.properties?.role === "track");
      L.geoJSON({ type: "FeatureCollection", features: track }, {
        pane: "runPane",
        style: () => ({ className: "compare-other-track", color: "#e67e22", weight: 3, dashArray: "6 6", opacity: 0.9 }),
      }).addTo(this.layer);
    } catch {
      /* the numbers are shown; the line is a bonus */
    }
    if (departs) {
      const icon = L.divIcon({ className: "compare-departs", html: "<span>⤳</span>", iconSize: [20, 20] });
      L.marker([departs.lat, departs.lon], { icon, pane: "runPane", title: `departs from the other run at ${departs.t_s} s` })
        .bindPopup(`This run leaves the other run's track here, t = ${fmt(departs.t_s, 1)} s (${m(departs.distance_m, 1)} away).`)
        .addTo(this.layer);
    }
    this.layer.addTo(this.map);
  }

  /** Show run's comparison; `others` are runs of the same mission it may be set beside. */
  async show(run, others, signal) {
    this.layer?.clearLayers();
    this.shownId = run.id;
    let c;
    try {
      c = await api.comparison(run.id, undefined, signal);
    } catch (err) {
      if (signal?.aborted || this.shownId !== run.id) return; // another run is shown now
      setChildren(this.el, h("p", { class: "hint" }, `No plan comparison: ${err.message}`));
      return;
    }
    if (signal?.aborted || this.shownId !== run.id) return;
    const choices = (others || []).filter((o) => o.id !== run.id);
    const select = h("select", { id: "compare-with", title: "set this run beside another run of the mission (e.g. its simulation)" },
      h("option", { value: "" }, "— beside another run —"),
      choices.map((o) => h("option", { value: o.id }, `#${o.id.slice(0, 10)} ${runStateText(o)}${o.seed !== null && o.seed !== undefined ? ` seed ${o.seed}` : ""}`)));
    const body = h("div", { id: "compare-body" }, block(c));
    select.onchange = () => this._beside(run.id, select.value, body, c);
    setChildren(this.el, h("details", { open: true }, h("summary", {}, "Plan comparison"), choices.length ? select : null, body));
  }

  async _beside(runId, otherId, body, alone) {
    if (!otherId) {
      setChildren(body, block(alone));
      this.layer?.clearLayers();
      return;
    }
    try {
      const both = await api.comparison(runId, otherId);
      if (this.shownId !== runId) return; // the panel shows another run now
      const d = both.divergence_m;
      const dep = both.departs;
      setChildren(body,
        h("p", { id: "compare-divergence" }, `Distance from the other run's track: mean ${m(d.mean)}, max ${m(d.max)}. `,
          dep ? `It first leaves it at t = ${fmt(dep.t_s, 1)} s (${m(dep.distance_m, 1)} away).` : "It never leaves it."),
        h("div", { class: "compare-side" }, block(both.run, "this run"), block(both.other, `#${otherId.slice(0, 10)}`)));
      this._drawOther(otherId, dep);
    } catch (err) {
      setChildren(body, h("p", { class: "error" }, `Cannot compare: ${err.message}`));
    }
  }
}
