// The legs of a route as the waypoint table shows them: for each waypoint, the leg that arrives
// there (from the previous waypoint, or from home for the primary route's first): its length,
// compass bearing and drive time. The times are the estimate's own (estimate.js: trapezoidal
// legs at the speed in effect where the leg starts), so the legs add up to the route's estimate.

import { legTimeS, profileSpeedMps } from "./estimate.js";
import { bearingDeg, distanceM } from "./geo.js";

/**
 * Legs of a route: an array with one entry per waypoint, {distance_m, bearing_deg, time_s}
 * (time_s undefined without robot numbers), or null for a first waypoint with no home leg.
 * origin: where the route starts (the primary starts at home), or null.
 */
export function routeLegs(route, robot, origin = null) {
  return legsWindow(route, robot, origin, 0, route.waypoints.length);
}

/**
 * The legs arriving at waypoints from..to-1 only (index k is waypoint from + k): the table asks
 * for the rows on screen, so an edit of a 1000-waypoint route costs 30 legs, not 1000.
 */
export function legsWindow(route, robot, origin, from, to) {
  const wps = route.waypoints;
  const end = Math.min(to, wps.length);
  const out = [];
  // The speed in effect where leg `from` starts: the last speed set at or before from - 1.
  let speed = robot ? profileSpeedMps(route.speed ?? "conservative", robot) : 0;
  for (let i = Math.min(from, wps.length) - 2; i >= 0; i--) {
    if (wps[i].speed_mps) {
      speed = wps[i].speed_mps;
      break;
    }
  }
  const leg = (a, b) => {
    const distance = distanceM(a, b);
    return {
      distance_m: distance,
      bearing_deg: bearingDeg(a, b),
      time_s: robot ? legTimeS(distance, speed, robot.max_body_accel_mps2) : undefined,
    };
  };
  for (let i = from; i < end; i++) {
    if (i === 0) {
      out.push(origin ? leg(origin, wps[0]) : null);
      continue;
    }
    if (wps[i - 1].speed_mps) speed = wps[i - 1].speed_mps; // applies from that waypoint on
    out.push(leg(wps[i - 1], wps[i]));
  }
  return out;
}

/** Three-digit compass bearing, as navigators write it: 045°. */
export function fmtBearing(deg) {
  if (!Number.isFinite(deg)) return "—";
  return `${String(Math.round(deg) % 360).padStart(3, "0")}°`;
}
