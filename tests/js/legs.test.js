// The waypoint table's legs, units for display, and the edits of several waypoints at once.
import assert from "node:assert/strict";
import { test } from "node:test";

import * as E from "../../static/js/edits.js";
import { routeEstimate } from "../../static/js/estimate.js";
import { MissionHistory } from "../../static/js/history.js";
import { fmtBearing, legsWindow, routeLegs } from "../../static/js/legs.js";
import { fmtLength, fmtSpeed, setImperial } from "../../static/js/units.js";

const robot = { conservative_speed_mps: 0.8, maximum_speed_mps: 2.0, max_body_accel_mps2: 0.5 };
const origin = { lat: 51.18, lon: -2.03 };
const route = {
  id: "primary",
  speed: "conservative",
  waypoints: [
    { lat: 51.1801, lon: -2.03 },
    { lat: 51.1801, lon: -2.0285, speed_mps: 1.5, pause_s: 4 },
    { lat: 51.1791, lon: -2.0285, scan: { sweep_deg: 90, rate_deg_s: 30 } },
    { lat: 51.1791, lon: -2.03 },
  ],
};

test("each leg has its length, bearing and time, and they add up to the route's estimate", () => {
  const legs = routeLegs(route, robot, origin);
  assert.equal(legs.length, 4);
  assert.ok(Math.abs(legs[0].distance_m - 11.1) < 0.1, "home to waypoint 1: 0.0001 deg north");
  assert.equal(fmtBearing(legs[0].bearing_deg), "000°");
  assert.equal(fmtBearing(legs[1].bearing_deg), "090°");
  assert.equal(fmtBearing(legs[2].bearing_deg), "180°");
  assert.equal(fmtBearing(legs[3].bearing_deg), "270°");
  const total = routeEstimate(route, robot, origin);
  const distance = legs.reduce((s, l) => s + l.distance_m, 0);
  const drive = legs.reduce((s, l) => s + l.time_s, 0);
  assert.ok(Math.abs(distance - total.distance_m) < 1e-9);
  assert.ok(Math.abs(drive + 4 + 3 - total.time_s) < 1e-9, "legs + pause + scan = the estimate");
  // The 1.5 m/s set at waypoint 2 drives the leg that leaves it, not the one that arrives.
  assert.ok(legs[2].time_s < legs[1].time_s * (legs[2].distance_m / legs[1].distance_m));
});

test("a window of legs is the same slice of the whole, speeds set before it included", () => {
  const all = routeLegs(route, robot, origin);
  for (const [from, to] of [[0, 4], [1, 3], [2, 4], [3, 4], [3, 9]]) {
    assert.deepEqual(legsWindow(route, robot, origin, from, to), all.slice(from, to));
  }
});

test("a backup has no leg from home, and without robot numbers no times", () => {
  const legs = routeLegs(route, null, null);
  assert.equal(legs[0], null);
  assert.equal(legs[1].time_s, undefined);
});

test("imperial units change what is shown, never the numbers", () => {
  setImperial(true);
  assert.equal(fmtLength(30.48), "100 ft");
  assert.equal(fmtLength(1609.344), "1.00 mi");
  assert.equal(fmtSpeed(0.44704), "1.0 mph");
  setImperial(false);
  assert.equal(fmtLength(30.48), "30 m");
  assert.equal(fmtLength(1500), "1.50 km");
  assert.equal(fmtSpeed(2), "2.0 m/s");
});

test("several waypoints move or go together, as one undo step", () => {
  let m = E.addRoute(E.newMission(origin));
  for (const wp of route.waypoints) m = E.insertWaypoint(m, 0, m.routes[0].waypoints.length, wp);
  const history = new MissionHistory();
  history.reset(m);
  history.apply((x) => E.moveWaypoints(x, 0, [1, 2], 0.001, -0.002), "move 2 waypoints");
  const moved = history.mission.routes[0].waypoints;
  assert.equal(moved[0], m.routes[0].waypoints[0], "unselected waypoints are shared");
  assert.ok(Math.abs(moved[1].lat - 51.1811) < 1e-12 && Math.abs(moved[2].lon + 2.0305) < 1e-12);
  assert.equal(moved[1].speed_mps, 1.5, "a move keeps the waypoint's other fields");
  history.apply((x) => E.deleteWaypoints(x, 0, [0, 3]), "delete 2 waypoints");
  assert.equal(history.mission.routes[0].waypoints.length, 2);
  history.undo();
  history.undo();
  assert.equal(history.mission, m, "two undos: back to the start");
  assert.equal(E.deleteWaypoints(m, 0, []), m);
  assert.equal(E.moveWaypoints(m, 0, [1], 0, 0), m);
});
