// The editor's quick estimate: the server's robot numbers with the mission's overrides, and the
// planner's leg formula (weed_core/mission/estimate.py leg_time_s).
import assert from "node:assert/strict";
import { test } from "node:test";

import { legTimeS, missionRobot, profileSpeedMps, routeEstimate, speedTitle } from "../../static/js/estimate.js";

const DEFAULTS = { conservative_speed_mps: 0.8, maximum_speed_mps: 2.0, max_body_accel_mps2: 1.0 };

test("leg times are the planner's trapezoid and triangle", () => {
  assert.equal(legTimeS(10, 1, 1), 11); // 1 s up, 9 m cruise, 1 s down (the doctest)
  assert.ok(Math.abs(legTimeS(0.5, 1, 1) - 1.414214) < 1e-6);
  assert.equal(legTimeS(0, 1, 1), 0);
});

test("the mission's robot overrides win over the server's defaults", () => {
  const mission = { settings: { robot: { conservative_speed_mps: 0.5, thermal: { tau_s: 10 } } } };
  assert.deepEqual(missionRobot(DEFAULTS, mission), { ...DEFAULTS, conservative_speed_mps: 0.5 });
  assert.deepEqual(missionRobot(DEFAULTS, {}), DEFAULTS);
  assert.equal(missionRobot(null, mission), null, "no numbers of its own without the server's");
  assert.equal(profileSpeedMps("maximum", DEFAULTS), 2.0);
  assert.equal(profileSpeedMps(1.3, DEFAULTS), 1.3);
  assert.match(speedTitle(missionRobot(DEFAULTS, mission)), /conservative 0.5 m\/s, maximum 2 m\/s/);
});

test("a route's time: legs at its speed from the origin, pauses, scans, speed changes", () => {
  const north = (m) => ({ lat: 51.18 + m / 111195, lon: -2.03 }); // ~1 m per 1/111195 deg
  const route = {
    speed: "conservative",
    waypoints: [
      { ...north(10), pause_s: 4 },
      { ...north(110), scan: { sweep_deg: 90, rate_deg_s: 30 }, speed_mps: 2 },
      north(210),
    ],
  };
  const est = routeEstimate(route, DEFAULTS, north(0));
  const expected = legTimeS(10, 0.8, 1) + 4 + legTimeS(100, 0.8, 1) + 3 + legTimeS(100, 2, 1);
  assert.ok(Math.abs(est.distance_m - 210) < 0.05, `${est.distance_m}`);
  assert.ok(Math.abs(est.time_s - expected) < 0.05, `${est.time_s} vs ${expected}`);
  const noRobot = routeEstimate(route, null);
  assert.equal(noRobot.time_s, undefined);
  assert.ok(Math.abs(noRobot.distance_m - 200) < 0.05);
});

test("a planned speed above the robot's maximum is estimated at the maximum it drives", () => {
  const north = (m) => ({ lat: 51.18 + m / 111195, lon: -2.03 });
  const route = { speed: 9, waypoints: [north(0), { ...north(100), speed_mps: 5 }, north(300)] };
  const est = routeEstimate(route, DEFAULTS);
  const expected = legTimeS(100, 2.0, 1) + legTimeS(200, 2.0, 1);
  assert.ok(Math.abs(est.time_s - expected) < 0.05, `${est.time_s} vs ${expected}`);
});
