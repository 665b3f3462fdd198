// Heading modes as the waypoint table's text, and back.
import assert from "node:assert/strict";
import { test } from "node:test";

import { headingText, parseHeading } from "../../static/js/headings.js";

test("every mode survives text and back", () => {
  const modes = [
    { mode: "along_track", offset_deg: 10 },
    { mode: "hold", heading_deg: 90 },
    { mode: "spin", rate_deg_s: -30 },
    { mode: "pan", amplitude_deg: 45, period_s: 8 },
    { mode: "look_at", lat: 51.18, lon: -2.03 },
  ];
  for (const heading of modes) assert.deepEqual(parseHeading(headingText(heading)).heading, heading, headingText(heading));
  assert.equal(headingText(undefined), "");
  assert.deepEqual(parseHeading("  "), { heading: undefined });
});

test("a bare number holds that compass heading, wrapped into 0..360", () => {
  assert.deepEqual(parseHeading("450").heading, { mode: "hold", heading_deg: 90 });
  assert.deepEqual(parseHeading("hold -90").heading, { mode: "hold", heading_deg: 270 });
});

test("bad text is an error that says what to type", () => {
  assert.match(parseHeading("track 200").error, /-180\.\.180/);
  assert.match(parseHeading("pan 0/8").error, /amplitude/);
  assert.match(parseHeading("look 95,0").error, /lat,lon/);
  assert.match(parseHeading("wobble").error, /use track/);
});
