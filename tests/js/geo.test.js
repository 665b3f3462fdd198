// The editor's display geodesy: distances and bearings within centimetres over a few km.
import assert from "node:assert/strict";
import { test } from "node:test";

import { bearingDeg, destination, distanceM, localFrame, nearestSegment, pathLengthM, yawToCompassDeg } from "../../static/js/geo.js";

const near = (a, b, tol, what) => assert.ok(Math.abs(a - b) <= tol, `${what}: ${a} vs ${b}`);

test("a degree of latitude is about 111.2 km, and a path adds its legs", () => {
  near(distanceM({ lat: 51, lon: -2 }, { lat: 52, lon: -2 }), 111195, 1, "1 deg");
  const pts = [{ lat: 51, lon: -2 }, { lat: 51.001, lon: -2 }, { lat: 51.002, lon: -2 }];
  near(pathLengthM(pts), distanceM(pts[0], pts[2]), 1e-6, "path");
  assert.equal(pathLengthM([pts[0]]), 0);
});

test("destination and bearing invert each other", () => {
  const start = { lat: 51.18, lon: -2.03 };
  for (const b of [0, 45, 135, 270]) {
    const end = destination(start, b, 500);
    near(distanceM(start, end), 500, 0.01, `distance at ${b}`);
    near(bearingDeg(start, end), b, 0.01, `bearing at ${b}`);
  }
});

test("the local frame puts east on x and north on y", () => {
  const frame = localFrame({ lat: 51.18, lon: -2.03 });
  const p = frame.fromEnu(100, -50);
  const back = frame.toEnu(p);
  near(back.x, 100, 1e-6, "x");
  near(back.y, -50, 1e-6, "y");
  assert.ok(p.lon > -2.03 && p.lat < 51.18);
});

test("the nearest segment and the compass heading of a yaw", () => {
  const pts = [{ lat: 0, lon: 0 }, { lat: 0, lon: 0.001 }, { lat: 0.001, lon: 0.001 }];
  assert.equal(nearestSegment(pts, { lat: 0.0006, lon: 0.0011 }), 1);
  near(yawToCompassDeg(0), 90, 1e-9, "east");
  near(yawToCompassDeg(Math.PI / 2), 0, 1e-9, "north");
});
