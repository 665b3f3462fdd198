// The campaign runs table's sort: what the first click on a heading puts on top.
import assert from "node:assert/strict";
import { test } from "node:test";

import { sortRuns } from "../../static/js/analysis_table.js";

const rows = [
  { index: 0, status: "completed", reason: "completed", outcome: "completed", sim_time_s: 90 },
  { index: 1, status: "failed", reason: "blocked", outcome: "failed/blocked", sim_time_s: 40 },
  { index: 2, status: "completed", reason: "completed", outcome: "completed", sim_time_s: 80 },
  { index: 3, status: "failed", reason: "disabled", outcome: "failed/disabled", sim_time_s: null },
];

test("the first sort by outcome puts the failures first, grouped by reason", () => {
  assert.deepEqual(sortRuns(rows, "outcome", 1).map((r) => r.index), [1, 3, 0, 2]);
  // Again reverses: successes first.
  assert.deepEqual(sortRuns(rows, "outcome", -1).map((r) => r.index), [0, 2, 3, 1]);
});

test("numbers sort as numbers with blanks last, ties by run index", () => {
  assert.deepEqual(sortRuns(rows, "sim_time_s", 1).map((r) => r.index), [1, 2, 0, 3]);
  assert.deepEqual(sortRuns(rows, "sim_time_s", -1).map((r) => r.index), [0, 2, 1, 3]);
});
