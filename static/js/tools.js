// The map tools: what a click on the map does (select, add waypoints, place a target) and the
// Geoman drawing of obstacles, lines, no-go areas, hazards and the geofence.

import { h } from "./dom.js";
import { pointsOf } from "./features.js";

export const TOOLS = [
  { id: "select", key: "v", icon: "⬉", label: "Select", title: "Select and drag waypoints and items (V, Esc)" },
  { id: "add", key: "a", icon: "✚", label: "Waypoint", title: "Add waypoints: click the map to append, click a leg to insert (A)" },
  { id: "obstacles", key: "o", icon: "▰", label: "Obstacle", title: "Draw a known obstacle polygon: click the corners, click the first to close (O)", draw: "Polygon" },
  { id: "line", key: "l", icon: "╱", label: "Line", title: "Draw a line obstacle (fence, wall) with a width: double-click or click the last point to finish (L)", draw: "Line" },
  { id: "nogo", key: "n", icon: "⊘", label: "No-go", title: "Draw a no-go area (N)", draw: "Polygon" },
  { id: "survey", key: "y", icon: "⬓", label: "Survey", title: "Draw the survey area the planner looks in; replaces the old one (Y)", draw: "Polygon" },
  { id: "interest_areas", key: "i", icon: "◈", label: "Interest", title: "Draw an interest area (where threats are likely) with the Plan tab's value (I)", draw: "Polygon" },
  { id: "geofence", key: "g", icon: "⬚", label: "Fence", title: "Draw the geofence the robot must stay inside; replaces the old one (G)", draw: "Polygon" },
  { id: "measure", key: "m", icon: "⟷", label: "Measure", title: "Measure a distance and bearing: click the start, then the end (M)" },
  { id: "target", key: "t", icon: "◎", label: "Target", title: "World only: place a target for the camera to find (T)", world: true },
  { id: "world.hazards", key: "h", icon: "⚠", label: "Hazard", title: "World only: draw a hazard the sonar cannot see, e.g. a steep bank (H)", draw: "Polygon", world: true },
  { id: "world.line", key: "j", icon: "‖", label: "Unk. fence", title: "World only: draw a line obstacle the planner does not know, e.g. a fence across the route; double-click to finish (J)", draw: "Line", world: true },
  { id: "world.obstacles", key: "u", icon: "◇", label: "Unknown", title: "World only: draw an obstacle the planner does not know, e.g. a fence across the route (U)", draw: "Polygon", world: true },
];

const HINTS = {
  select: "Drag waypoints to move them · click a waypoint or item to edit it",
  add: "Click the map to append a waypoint to the route under edit · click a leg to insert between",
  target: "Click the map to place a target (world only)",
  measure: "Click the start, then the end: length and compass bearing · Esc clears",
};

export class Tools {
  /** app: {map, onAddPoint(latlng, e), onTargetPoint(latlng), onShapeDrawn(tool, points),
   *  onMeasurePoint(latlng), onToolChange(id)} */
  constructor(container, hintEl, app) {
    this.app = app;
    this.hintEl = hintEl;
    this.current = "select";
    this.buttons = new Map();
    for (const tool of TOOLS) {
      const button = h(
        "button",
        {
          class: `tool${tool.world ? " world" : ""}`,
          title: tool.title,
          "aria-pressed": "false",
          dataset: { tool: tool.id },
          onclick: () => this.set(this.current === tool.id && tool.id !== "select" ? "select" : tool.id),
        },
        h("span", { class: "tool-icon" }, tool.icon),
        h("span", { class: "tool-label" }, tool.label),
      );
      if (tool.id === "target") container.append(h("span", { class: "tool-sep", title: "world only (simulator)" }, "world"));
      this.buttons.set(tool.id, button);
      container.append(button);
    }
    const map = app.map;
    map.pm.setGlobalOptions({ snappable: true, snapDistance: 12, allowSelfIntersection: false });
    map.on("pm:create", (e) => {
      const tool = this.current;
      const latlngs = e.layer.getLatLngs();
      e.layer.remove();
      const ring = Array.isArray(latlngs[0]) ? latlngs[0] : latlngs;
      this.set("select");
      this.app.onShapeDrawn(tool, pointsOf(ring));
    });
    this.set("select");
  }

  byKey(key) {
    return TOOLS.find((t) => t.key === key);
  }

  set(id) {
    const map = this.app.map;
    if (map.pm.globalDrawModeEnabled()) map.pm.disableDraw();
    this.current = id;
    for (const [toolId, button] of this.buttons) {
      button.classList.toggle("active", toolId === id);
      button.setAttribute("aria-pressed", String(toolId === id));
    }
    const tool = TOOLS.find((t) => t.id === id);
    if (tool?.draw) {
      const styles = { nogo: "#c62828", geofence: "#2e7d32", line: "#5d4037", obstacles: "#5d4037", survey: "#0277bd", interest_areas: "#ef6c00" };
      const color = styles[id] || "#7b1fa2";
      map.pm.enableDraw(tool.draw, {
        templineStyle: { color },
        hintlineStyle: { color, dashArray: [5, 5] },
        pathOptions: { color },
        finishOn: tool.draw === "Line" ? "dblclick" : null,
      });
    }
    map.getContainer().dataset.tool = id;
    this.app.onToolChange?.(id);
    this.hintEl.textContent = tool?.draw
      ? `${tool.title.replace(/ \([A-Z]\)$/, "")} · Esc cancels`
      : HINTS[id] || "";
  }

  /** Handle a plain map click for the current tool; returns true when it did something. */
  mapClick(e) {
    if (this.current === "add") {
      this.app.onAddPoint(e.latlng, e);
      return true;
    }
    if (this.current === "measure") {
      this.app.onMeasurePoint?.(e.latlng);
      return true;
    }
    if (this.current === "target") {
      this.app.onTargetPoint(e.latlng);
      this.set("select");
      return true;
    }
    return false;
  }
}
