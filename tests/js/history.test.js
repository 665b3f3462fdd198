// The edit history: undo and redo move between snapshots, dirty follows the saved one.
import assert from "node:assert/strict";
import { test } from "node:test";

import * as E from "../../static/js/edits.js";
import { MissionHistory } from "../../static/js/history.js";

function started() {
  const history = new MissionHistory();
  history.reset(E.newMission({ lat: 0, lon: 0 }, "start"));
  return history;
}

test("undo and redo walk the snapshots, with their labels", () => {
  const history = started();
  const first = history.mission;
  assert.equal(history.apply((m) => E.patchMission(m, { name: "a" }), "rename a"), true);
  const second = history.mission;
  history.apply((m) => E.patchMission(m, { name: "b" }), "rename b");
  assert.equal(history.undoLabel, "rename b");
  assert.equal(history.undo(), true);
  assert.equal(history.mission, second, "undo gives back the very snapshot");
  assert.equal(history.redoLabel, "rename b");
  history.undo();
  assert.equal(history.mission, first);
  assert.equal(history.undo(), false, "nothing left to undo");
  history.redo();
  history.redo();
  assert.equal(history.mission.name, "b");
  assert.equal(history.redo(), false);
});

test("an edit after an undo drops the redo branch", () => {
  const history = started();
  history.apply((m) => E.patchMission(m, { name: "a" }), "a");
  history.undo();
  history.apply((m) => E.patchMission(m, { name: "c" }), "c");
  assert.equal(history.canRedo, false);
  assert.equal(history.mission.name, "c");
});

test("an edit that changes nothing is no undo step", () => {
  const history = started();
  assert.equal(history.apply((m) => m, "nothing"), false);
  assert.equal(history.apply(() => undefined, "nothing"), false);
  assert.equal(history.canUndo, false);
});

test("dirty until saved; a server copy is adopted without an undo step", () => {
  const history = started();
  assert.equal(history.dirty, false);
  history.apply((m) => E.patchMission(m, { name: "edited" }), "rename");
  assert.equal(history.dirty, true);
  const fromServer = { ...history.mission, name: "edited (server)" };
  history.markSaved(fromServer);
  assert.equal(history.dirty, false);
  assert.equal(history.mission, fromServer);
  assert.equal(history.saved, fromServer);
  assert.equal(history.undoLabel, "rename", "the adoption added no step");
});

test("listeners hear every change with its reason, until they unsubscribe", () => {
  const history = started();
  const heard = [];
  const stop = history.subscribe((mission, previous, reason) => heard.push([mission.name, previous.name, reason]));
  history.apply((m) => E.patchMission(m, { name: "x" }), "rename");
  history.undo();
  stop();
  history.redo();
  assert.deepEqual(heard, [
    ["x", "start", "rename"],
    ["start", "x", "undo rename"],
  ]);
});

test("the history keeps the last 300 steps", () => {
  const history = started();
  for (let i = 0; i < 310; i++) history.apply((m) => E.patchMission(m, { name: `n${i}` }), `step ${i}`);
  let undone = 0;
  while (history.undo()) undone++;
  assert.equal(undone, 300);
  assert.equal(history.mission.name, "n9");
});
