// The three-way merge of a refused save: their changes are taken where this tab changed nothing.
import assert from "node:assert/strict";
import { test } from "node:test";

import { changes, mergeMissions, preview, resolveMerge, same } from "../../static/js/merge.js";

const base = {
  name: "base",
  settings: { time_budget_s: 600 },
  routes: [
    { id: "primary", name: "P", waypoints: [{ lat: 1, lon: 1 }] },
    { id: "backup", name: "B", waypoints: [{ lat: 2, lon: 2 }] },
  ],
};

test("deep equality ignores undefined keys and key order", () => {
  assert.equal(same({ a: 1, b: undefined }, { a: 1 }), true);
  assert.equal(same({ a: [1, { b: 2 }] }, { a: [1, { b: 2 }] }), true);
  assert.equal(same([1, 2], [2, 1]), false);
  assert.equal(same(null, {}), false);
});

test("lists of items with ids change item by item", () => {
  const renamed = { ...base, routes: [base.routes[0], { ...base.routes[1], name: "B2" }] };
  assert.deepEqual(changes(base, renamed), [{ path: "routes[backup].name", value: "B2" }]);
});

test("their edit of another field is taken, both edits of one field are a conflict", () => {
  const theirs = { ...base, name: "theirs", settings: { time_budget_s: 900 } };
  const mine = { ...base, name: "mine", routes: [{ ...base.routes[0], name: "Mine P" }, base.routes[1]] };
  const result = mergeMissions({ baseServer: base, theirs, baseLocal: base, mine });
  assert.deepEqual(result.taken, ["settings.time_budget_s"]);
  assert.deepEqual(result.conflicts, [{ path: "name", mine: "mine", theirs: "theirs" }]);
  assert.equal(result.merged.settings.time_budget_s, 900);
  assert.equal(result.merged.routes[0].name, "Mine P");
  assert.equal(result.merged.name, "mine", "a conflict keeps mine until the user decides");
  assert.equal(resolveMerge(result, () => "theirs").name, "theirs");
  assert.equal(resolveMerge(result, () => "mine").name, "mine");
});

test("a route they deleted is deleted; the same edit on both sides is no conflict", () => {
  const theirs = { ...base, name: "same", routes: [base.routes[0]] };
  const mine = { ...base, name: "same" };
  const result = mergeMissions({ baseServer: base, theirs, baseLocal: base, mine });
  assert.deepEqual(result.conflicts, []);
  assert.deepEqual(result.merged.routes.map((r) => r.id), ["primary"]);
});

test("previews are short", () => {
  assert.equal(preview(undefined), "(deleted)");
  assert.equal(preview([1]), "1 item");
  assert.equal(preview("x".repeat(100)).length, 78);
});
