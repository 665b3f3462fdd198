// The App's editing actions a QGroundControl or Mission Planner user reaches for: several
// waypoints deleted together, insert and start a route from the right-click menu, measuring,
// the table's legs and the display units. Mixed into the App (main.js) to keep it one concept
// a file; each method runs with the App as this.

import * as E from "./edits.js";
import { missionRobot } from "./estimate.js";
import { toast } from "./dom.js";
import { legsWindow } from "./legs.js";
import { mapMenuItems, waypointMenuItems, waypointMenuTitle } from "./mapmenu.js";
import { renderRoutes } from "./panels.js";
import { isImperial } from "./units.js";

const L = window.L;

/** Methods mixed into the App (see mixInto). */
export class EditingActions {
  /** Delete every waypoint of the selection: one undo step. */
  deleteMarked() {
    const indices = this.selection.indices;
    if (!indices.length) return;
    const r = this.ui.active;
    this.selection.clear();
    this.apply((m) => E.deleteWaypoints(m, r, indices), `delete ${indices.length} waypoints`);
    this.select(r, null);
  }

  /** Insert a waypoint at p before index at of route r and select it. */
  insertAt(r, at, p) {
    this.apply((m) => E.insertWaypoint(m, r, at, { lat: p.lat, lon: p.lon }), `add waypoint ${at + 1}`);
    this.select(r, at);
  }

  /** A new backup route whose first waypoint is p (one undo step), then add its others. */
  startRouteAt(p) {
    this.apply((m) => {
      const next = E.addRoute(m);
      return E.insertWaypoint(next, next.routes.length - 1, 0, { lat: p.lat, lon: p.lon });
    }, "start a new route");
    const r = this.history.mission.routes.length - 1;
    this.setActive(r);
    this.select(r, 0);
    this.tools.set("add");
    toast("New route started: click the map to add its waypoints");
  }

  measureFrom(p) {
    this.tools.set("measure");
    this.measure.from(p);
  }

  _mapMenu(e) {
    L.DomEvent.preventDefault(e.originalEvent);
    this.menu.open(e.containerPoint, `${e.latlng.lat.toFixed(6)}, ${e.latlng.lng.toFixed(6)}`, mapMenuItems(this, e));
  }

  _waypointMenu(r, i, e) {
    this.menu.open(e.containerPoint, waypointMenuTitle(this, r, i), waypointMenuItems(this, r, i));
  }

  /** The legs arriving at waypoints from..to-1 of a route, for the table's rows on screen. */
  _legs(route, from, to) {
    const m = this.history.mission;
    const origin = m.routes[0] === route ? m.origin : null; // the primary starts at home
    return legsWindow(route, missionRobot(this.config.robot, m), origin, from, to);
  }

  /** The map's scale bar in the chosen units. */
  _scale() {
    this.scaleControl?.remove();
    const imperial = isImperial();
    this.scaleControl = L.control.scale({ imperial, metric: !imperial, maxWidth: 160, position: "bottomleft" }).addTo(this.map);
  }

  /** The display units changed: redraw what shows lengths and speeds. */
  unitsChanged() {
    this._scale();
    const m = this.history.mission;
    this.table.update(null, -1);
    this.table.update(this.route, this.ui.selected?.i ?? -1);
    this.checks.update(m);
    renderRoutes(document.getElementById("route-list"), this);
    this.legend.update();
    this.budget.update(m, this.config.robot, this.checks.result?.estimate?.total_time_s);
  }
}

/** Give cls (the App) every method of EditingActions. */
export function mixInto(cls) {
  for (const name of Object.getOwnPropertyNames(EditingActions.prototype)) {
    if (name !== "constructor") cls.prototype[name] = EditingActions.prototype[name];
  }
}
