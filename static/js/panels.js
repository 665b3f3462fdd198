// The Mission tab (routes, settings, map items) and the property popup of a map item.

import { h, setChildren, fmtDistance } from "./dom.js";
import * as E from "./edits.js";
import { missionRobot, speedTitle } from "./estimate.js";
import { pathLengthM } from "./geo.js";
import { routeColour } from "./routes.js";

const OBSTACLE_KINDS = ["building", "wall", "fence", "vehicle", "vegetation", "tree", "pole", "rock", "other"];
const HAZARD_KINDS = ["steep_bank", "ditch", "water", "soft_ground", "other"];
const TARGET_KINDS = ["technical", "sniper", "ied", "vehicle", "person", "other"];

function field(label, input, title) {
  return h("label", { class: "field", title }, h("span", {}, label), input);
}

function numberInput(value, onValue, attrs = {}) {
  return h("input", {
    type: "number",
    step: "any",
    value: value ?? "",
    ...attrs,
    onchange: (e) => {
      const v = Number(e.target.value);
      if (e.target.value === "" || !Number.isFinite(v)) {
        e.target.classList.add("invalid");
        return;
      }
      onValue(v);
    },
  });
}

function select(options, value, onValue) {
  return h(
    "select",
    { onchange: (e) => onValue(e.target.value) },
    options.map((o) => h("option", { value: o, selected: o === value }, o.replace("_", " "))),
  );
}

/** Render the route list: app has history, ui.active, setActive(r), apply(edit, label). */
export function renderRoutes(container, app) {
  const mission = app.history.mission;
  const rows = mission.routes.map((route, r) => {
    const speed = route.speed ?? "conservative";
    return h(
      "div",
      { class: `route-row${r === app.ui.active ? " active" : ""}`, dataset: { route: String(r) } },
      h("button", { class: "swatch-btn", title: "edit this route (R cycles)", onclick: () => app.setActive(r) }, h("span", { class: "swatch", style: { background: routeColour(r) } })),
      h("input", {
        type: "text",
        class: "route-name",
        value: route.name || route.id,
        title: `route ${route.id}`,
        onfocus: () => app.setActive(r),
        onchange: (e) => app.apply((m) => E.patchRoute(m, r, { name: e.target.value }), "rename route"),
      }),
      h("span", { class: "route-meta", title: "waypoints · length" }, `${r === 0 ? "primary" : `backup ${r}`} · ${route.waypoints.length} wp · ${fmtDistance(pathLengthM(route.waypoints))}`),
      h(
        "select",
        {
          title: speedTitle(missionRobot(app.config?.robot, mission)),
          onchange: (e) => {
            const v = e.target.value;
            app.apply((m) => E.patchRoute(m, r, { speed: v === "custom" ? 1.2 : v }), "route speed");
          },
        },
        ["conservative", "maximum", "custom"].map((o) =>
          h("option", { value: o, selected: typeof speed === "number" ? o === "custom" : o === speed }, o),
        ),
      ),
      typeof speed === "number"
        ? numberInput(speed, (v) => app.apply((m) => E.patchRoute(m, r, { speed: v }), "route speed"), { class: "small", title: "m/s", min: 0.05, max: 10 })
        : null,
      h("button", { class: "icon", title: "move up (make it tried earlier; top is the primary)", disabled: r === 0, onclick: () => app.moveRoute(r, r - 1) }, "↑"),
      h("button", { class: "icon danger", title: "remove this route", disabled: mission.routes.length <= 1, onclick: () => app.removeRoute(r) }, "✕"),
    );
  });
  setChildren(container, rows);
}

/** Render the mission settings form. */
export function renderSettings(container, app) {
  const m = app.history.mission;
  const s = m.settings || {};
  setChildren(
    container,
    h(
      "div",
      { class: "row" },
      field("time budget, min", numberInput(((s.time_budget_s ?? 3600) / 60).toFixed(1), (v) => app.apply((x) => E.patchSettings(x, { time_budget_s: v * 60 }), "time budget"), { min: 0.1 }), "the mission must end within this time (one hour at the competition)"),
      field("arrival radius, m", numberInput(s.waypoint_radius_m ?? 3, (v) => app.apply((x) => E.patchSettings(x, { waypoint_radius_m: v }), "arrival radius"), { min: 0.1 }), "a waypoint counts as reached within this distance"),
    ),
    h(
      "div",
      { class: "row" },
      // Shown to 7 decimals (about 1 cm, as the waypoint table); the stored origin keeps its bits.
      field("origin lat", numberInput(Number(m.origin.lat.toFixed(7)), (v) => app.apply((x) => E.patchMission(x, { origin: { ...x.origin, lat: v } }), "origin"))),
      field("origin lon", numberInput(Number(m.origin.lon.toFixed(7)), (v) => app.apply((x) => E.patchMission(x, { origin: { ...x.origin, lon: v } }), "origin"))),
      h("button", { title: "put the origin (grid 0,0) at the map centre", onclick: () => app.originToCentre() }, "origin here"),
    ),
    h(
      "label",
      { class: "check", title: "no sensor noise: for deterministic rehearsals" },
      h("input", { type: "checkbox", checked: Boolean(s.perfect_sensing), onchange: (e) => app.apply((x) => E.patchSettings(x, { perfect_sensing: e.target.checked }), "perfect sensing") }),
      " perfect sensing",
    ),
    field("description", h("textarea", { rows: 2, value: m.description || "", onchange: (e) => app.apply((x) => E.patchMission(x, { description: e.target.value }), "description") })),
  );
}

function groupLabel(group) {
  if (group === "survey") return "Survey area";
  return group === "geofence" ? "Geofence" : E.ITEM_GROUPS[group].label;
}

const renderedItems = new WeakMap(); // container -> the groups it shows, to skip no-op renders

/** Render the obstacles, no-go areas, geofence and world items, one collapsible group each. */
export function renderItems(container, app) {
  const m = app.history.mission;
  const groups = [m.geofence, ...Object.keys(E.ITEM_GROUPS).map((g) => E.getGroup(m, g))];
  const last = renderedItems.get(container);
  if (last && last.length === groups.length && last.every((g, k) => g === groups[k])) return;
  renderedItems.set(container, groups);
  const sections = [];
  if (m.geofence) {
    sections.push(h("li", { class: "item-row", onclick: () => app.focusItem("geofence", "geofence") }, h("span", { class: "item-kind" }, "Geofence"), h("span", { class: "item-name" }, `${m.geofence.points.length} corners`)));
  }
  for (const group of Object.keys(E.ITEM_GROUPS)) {
    const items = E.getGroup(m, group);
    if (!items.length) continue;
    const world = group.startsWith("world.");
    sections.push(
      h(
        "details",
        { class: `item-group${world ? " world" : ""}`, open: items.length <= 8 },
        h("summary", {}, `${groupLabel(group)} × ${items.length}`),
        h("ul", { class: "items" }, items.map((item) =>
          h(
            "li",
            { class: `item-row${world ? " world" : ""}`, title: "show on the map", onclick: () => app.focusItem(group, item.id) },
            h("span", { class: "item-name" }, item.name || item.id),
            h("span", { class: "hint" }, item.kind ? item.kind.replace("_", " ") : ""),
          ),
        )),
      ),
    );
  }
  setChildren(container, sections.length ? sections : h("p", { class: "hint" }, "No obstacles, areas or world items yet: draw them with the map tools."));
}

/** Build the property form of a map item for its popup. */
export function itemForm(app, group, id, close) {
  const m = app.history.mission;
  const patch = (p, label) => app.apply((x) => (group === "geofence" || group === "survey" ? x : E.patchItem(x, group, id, p)), label);
  const remove = (x) => {
    if (group === "geofence") return E.setGeofence(x, null);
    if (group === "survey") return E.patchSurvey(x, { area: null });
    return E.deleteItem(x, group, id);
  };
  const del = () => {
    close();
    app.apply(remove, `delete ${groupLabel(group).toLowerCase()}`);
  };
  const actions = h(
    "div",
    { class: "row" },
    group === "world.targets" ? null : h("button", { title: "drag the corners to reshape; Esc ends", onclick: () => { close(); app.editShape(group, id); } }, "Edit shape"),
    h("button", { class: "danger", onclick: del }, "Delete"),
  );
  if (group === "geofence") {
    return h("div", { class: "item-form" }, h("h3", {}, "Geofence"), h("p", { class: "hint" }, `${m.geofence.points.length} corners; the robot must stay inside.`), actions);
  }
  if (group === "survey") {
    return h("div", { class: "item-form" }, h("h3", {}, "Survey area"), h("p", { class: "hint" }, `${m.survey.area.length} corners; the planner looks here (the geofence when there is none).`), actions);
  }
  const item = E.getGroup(m, group).find((it) => it.id === id);
  if (!item) return h("div", {}, "gone");
  const fields = [
    field("name", h("input", { type: "text", value: item.name || "", onchange: (e) => patch({ name: e.target.value }, "rename") })),
  ];
  if (group === "obstacles" || group === "world.obstacles") {
    fields.push(field("kind", select(OBSTACLE_KINDS, item.kind || "other", (v) => patch({ kind: v }, "obstacle kind"))));
    fields.push(field("height, m", numberInput(item.height_m ?? 2, (v) => patch({ height_m: v }, "obstacle height"), { min: 0.01 })));
    if (item.shape === "line") fields.push(field("width, m", numberInput(item.width_m ?? 0.3, (v) => patch({ width_m: v }, "line width"), { min: 0.01 })));
  } else if (group === "interest_areas") {
    fields.push(field("value", numberInput(item.value ?? 1, (v) => patch({ value: v }, "interest value"), { min: 0 }), "what covering all of it is worth (0: ignore)"));
  } else if (group === "world.hazards") {
    fields.push(field("kind", select(HAZARD_KINDS, item.kind || "steep_bank", (v) => patch({ kind: v }, "hazard kind"))));
  } else if (group === "world.targets") {
    fields.push(field("kind", select(TARGET_KINDS, item.kind || "other", (v) => patch({ kind: v }, "target kind"))));
    fields.push(field("size, m", numberInput(item.size_m ?? 2, (v) => patch({ size_m: v }, "target size"), { min: 0.01 })));
  }
  const world = group.startsWith("world.") ? h("p", { class: "hint world" }, "World only: the simulator sees it, the planner does not.") : null;
  const title = item.name && item.name !== item.id ? `${item.name} (${item.id})` : item.id;
  return h("div", { class: "item-form" }, h("h3", {}, `${groupLabel(group)} · ${title}`), world, ...fields, actions);
}
