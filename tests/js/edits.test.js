// The editor's pure mission edits: each returns a new mission, shares what it did not change,
// and leaves the mission it was given as it was.
import assert from "node:assert/strict";
import { test } from "node:test";

import * as E from "../../static/js/edits.js";

function sample() {
  let m = E.newMission({ lat: 51.18, lon: -2.03 }, "sample");
  m = E.addRoute(m);
  m = E.insertWaypoint(m, 0, 0, { lat: 51.18, lon: -2.03 });
  m = E.insertWaypoint(m, 0, 1, { lat: 51.181, lon: -2.03 });
  m = E.insertWaypoint(m, 0, 2, { lat: 51.182, lon: -2.03 });
  return m;
}

test("a new mission has every list the editor relies on", () => {
  const m = E.newMission({ lat: 1, lon: 2 });
  assert.deepEqual(m.origin, { lat: 1, lon: 2 });
  assert.equal(m.name, "untitled");
  assert.deepEqual(m.world, { obstacles: [], hazards: [], targets: [] });
  assert.deepEqual(E.normalise({ name: "bare", origin: m.origin }).world, m.world);
});

test("routes get fresh ids: the first is the primary, then backups", () => {
  let m = E.addRoute(E.newMission({ lat: 0, lon: 0 }));
  m = E.addRoute(m);
  m = E.addRoute(m);
  assert.deepEqual(m.routes.map((r) => r.id), ["primary-1", "backup-1", "backup-2"]);
  assert.deepEqual(m.routes.map((r) => r.name), ["Primary", "Backup 1", "Backup 2"]);
  const moved = E.moveRoute(m, 2, 0);
  assert.deepEqual(moved.routes.map((r) => r.id), ["backup-2", "primary-1", "backup-1"]);
  assert.equal(E.moveRoute(m, 0, 5), m, "a move out of range changes nothing");
});

test("an edit copies only the path to what changed", () => {
  const m = sample();
  const before = structuredClone(m);
  const moved = E.moveWaypoint(m, 0, 1, 51.5, -2.5);
  assert.deepEqual(m, before, "the given mission is untouched");
  assert.notEqual(moved.routes[0], m.routes[0]);
  assert.equal(moved.routes[0].waypoints[0], m.routes[0].waypoints[0]);
  assert.deepEqual(moved.routes[0].waypoints[1], { lat: 51.5, lon: -2.5 });
  assert.equal(moved.obstacles, m.obstacles);
  assert.equal(E.moveWaypoint(m, 0, 1, 51.181, -2.03), m, "moving to the same place is no edit");
});

test("patching a waypoint with undefined removes the key", () => {
  const m = E.patchWaypoint(sample(), 0, 1, { pause_s: 5, speed_mps: 1.5 });
  assert.equal(m.routes[0].waypoints[1].pause_s, 5);
  const cleared = E.patchWaypoint(m, 0, 1, { pause_s: undefined });
  assert.equal("pause_s" in cleared.routes[0].waypoints[1], false);
  assert.equal(cleared.routes[0].waypoints[1].speed_mps, 1.5);
});

test("reorder and delete keep the other waypoints in order", () => {
  const m = sample();
  const lats = (x) => x.routes[0].waypoints.map((w) => w.lat);
  assert.deepEqual(lats(E.reorderWaypoint(m, 0, 0, 2)), [51.181, 51.182, 51.18]);
  assert.deepEqual(lats(E.deleteWaypoint(m, 0, 1)), [51.18, 51.182]);
  assert.equal(E.reorderWaypoint(m, 0, 0, 3), m, "a reorder out of range changes nothing");
});

test("map items get ids unique across groups and routes", () => {
  let m = sample();
  m = E.addItem(m, "obstacles", { kind: "tree", points: [] });
  m = E.addItem(m, "obstacles", { kind: "wall", points: [] });
  m = E.addItem(m, "world.targets", { kind: "ied", lat: 51.18, lon: -2.03 });
  assert.deepEqual(m.obstacles.map((o) => o.id), ["obs-1", "obs-2"]);
  assert.equal(m.world.targets[0].id, "tgt-1");
  assert.equal(E.freshId(m, "primary"), "primary-2", "ids of routes count as used");
  const patched = E.patchItem(m, "world.targets", "tgt-1", { name: "bomb" });
  assert.equal(patched.world.targets[0].name, "bomb");
  assert.equal(patched.obstacles, m.obstacles);
  assert.equal(E.patchItem(m, "obstacles", "nope", { kind: "x" }), m);
  assert.deepEqual(E.deleteItem(m, "obstacles", "obs-1").obstacles.map((o) => o.id), ["obs-2"]);
});

test("the server gets no empty route and no empty geofence", () => {
  let m = E.addRoute(sample());
  m = E.setGeofence(m, null);
  const out = E.forServer(m);
  assert.equal(out.routes.length, 1);
  assert.equal("geofence" in out, false);
  const fenced = E.forServer(E.setGeofence(m, [{ lat: 0, lon: 0 }]));
  assert.deepEqual(fenced.geofence, { points: [{ lat: 0, lon: 0 }] });
  assert.equal(m.routes.length, 2, "forServer leaves the editor's mission as it was");
});

test("settings patches merge", () => {
  const m = E.patchSettings(sample(), { robot: { conservative_speed_mps: 0.5 } });
  assert.deepEqual(m.settings, { time_budget_s: 3600, robot: { conservative_speed_mps: 0.5 } });
});
