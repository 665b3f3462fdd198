// The campaign runs table's sort: what the first click on a heading puts on top.
import assert from "node:assert/strict";
import { test } from "node:test";

import { paramDigits, sortRuns } from "../../static/js/analysis_table.js";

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

test("a varied count reads as whole numbers, a varied measure with two decimals", () => {
  const drawn = [
    { params: { "world.unknown_obstacles": 3, "robot.gps.sigma_m": 0.5, speed_profile: "maximum" } },
    { params: { "world.unknown_obstacles": 0, "robot.gps.sigma_m": 1, speed_profile: "conservative" } },
    { params: {} },
  ];
  assert.equal(paramDigits(drawn, "world.unknown_obstacles"), 0);
  assert.equal(paramDigits(drawn, "robot.gps.sigma_m"), 2);
  assert.equal(paramDigits(drawn, "speed_profile"), 2); // no numbers: digits do not apply
});
