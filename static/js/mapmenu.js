// What the right-click menu offers: on the map (insert on a leg, add, set home, start a route,
// measure) and on a waypoint (delete it or the selected ones, set home, start a route, measure).
// Each action is one undo step.

import * as E from "./edits.js";

function routeName(route, r) {
  return `${route.name || route.id}${r === 0 ? " (primary)" : ""}`;
}

/** Actions at a point {lat, lon} of the map or of a waypoint, shared by both menus. */
function placeItems(app, p) {
  return [
    { id: "home", label: "Set home (start) here", title: "move the mission origin, where the robot starts", action: () => app.apply((m) => E.patchMission(m, { origin: { lat: p.lat, lon: p.lon } }), "set home") },
    { id: "new-route", label: "Start a new route here", title: "a new backup route whose first waypoint is here; then click to add its others", action: () => app.startRouteAt(p) },
    { id: "measure", label: "Measure from here", title: "distance and bearing to the next click", action: () => app.measureFrom(p) },
  ];
}

/** The map menu at a Leaflet mouse event. */
export function mapMenuItems(app, e) {
  const p = { lat: e.latlng.lat, lon: e.latlng.lng };
  const r = app.ui.active;
  const route = app.history.mission.routes[r];
  const leg = app.routes.legAt(e.containerPoint);
  const onLeg = leg && leg.r === r && route;
  return [
    onLeg
      ? { id: "insert", label: `Insert waypoint here (between ${leg.seg + 1} and ${leg.seg + 2})`, action: () => app.insertAt(r, leg.seg + 1, p) }
      : null,
    route ? { id: "add", label: `Add waypoint here (after ${route.waypoints.length} of ${routeName(route, r)})`, action: () => app.insertAt(r, route.waypoints.length, p) } : null,
    ...placeItems(app, p),
  ];
}

/** The menu of waypoint i of route r. */
export function waypointMenuItems(app, r, i) {
  const route = app.history.mission.routes[r];
  const wp = route.waypoints[i];
  const group = r === app.ui.active && app.selection.size > 1 && app.selection.marked.has(i);
  return [
    r !== app.ui.active ? { id: "edit-route", label: `Edit ${routeName(route, r)}`, action: () => app.setActive(r) } : null,
    group
      ? { id: "delete", label: `Delete the ${app.selection.size} selected waypoints`, danger: true, action: () => app.deleteMarked() }
      : { id: "delete", label: `Delete waypoint ${i + 1}`, danger: true, action: () => app.deleteWaypoint(r, i) },
    ...placeItems(app, wp),
  ];
}

/** The menu's title for waypoint i of route r. */
export function waypointMenuTitle(app, r, i) {
  return `${routeName(app.history.mission.routes[r], r)} · waypoint ${i + 1}`;
}
