// The editor's quick estimate of a route, shown at once while the server's planner estimate
// (weed_core/mission/estimate.py) is on its way. The robot's numbers are not written here:
// they come from /api/config ("robot", RobotConfig's defaults) with the mission's own
// settings.robot overrides applied, and the formula is the planner's (trapezoidal legs from
// standstill to standstill, plus pauses and scan sweeps), so both agree to within the
// spherical distance's centimetres.

import { distanceM } from "./geo.js";

const FIELDS = ["conservative_speed_mps", "maximum_speed_mps", "max_body_accel_mps2"];

/** The robot numbers a mission runs with: the server's defaults, then the mission's overrides.
 *  null when the defaults are unknown (no /api/config): the editor then shows no local time. */
export function missionRobot(defaults, mission) {
  if (!defaults) return null;
  const overrides = mission?.settings?.robot ?? {};
  const robot = {};
  for (const key of FIELDS) {
    const value = typeof overrides[key] === "number" && overrides[key] > 0 ? overrides[key] : defaults[key];
    if (!(typeof value === "number" && value > 0)) return null;
    robot[key] = value;
  }
  return robot;
}

/** The cruise speed of a route's speed setting: a profile name or m/s. */
export function profileSpeedMps(speed, robot) {
  if (typeof speed === "number") return speed;
  return speed === "maximum" ? robot.maximum_speed_mps : robot.conservative_speed_mps;
}

/** The speed the robot drives for a planned one: at most its maximum (RobotConfig's
 *  drivable_speed_mps; the Checks tab says when a plan asks for more). */
export function drivableSpeedMps(speedMps, robot) {
  return Math.min(speedMps, robot.maximum_speed_mps);
}

/** Time to drive a leg from standstill to standstill, s (the planner's leg_time_s). */
export function legTimeS(lengthM, speedMps, accelMps2) {
  if (lengthM <= 0) return 0;
  if (lengthM >= (speedMps * speedMps) / accelMps2) return lengthM / speedMps + speedMps / accelMps2;
  return 2 * Math.sqrt(lengthM / accelMps2);
}

/** Distance and time of a route: {distance_m, time_s}; from the origin when one is given (the
 *  primary route starts there). time_s is undefined without robot numbers. */
export function routeEstimate(route, robot, origin = null) {
  const wps = route.waypoints;
  let distance = 0;
  let time = 0;
  let speed = robot ? drivableSpeedMps(profileSpeedMps(route.speed ?? "conservative", robot), robot) : 0;
  const leg = (a, b) => {
    const length = distanceM(a, b);
    distance += length;
    if (robot) time += legTimeS(length, speed, robot.max_body_accel_mps2);
  };
  if (origin && wps.length) leg(origin, wps[0]);
  for (let i = 0; i < wps.length; i++) {
    const wp = wps[i];
    time += wp.pause_s || 0;
    if (wp.scan) time += wp.scan.sweep_deg / wp.scan.rate_deg_s;
    if (wp.speed_mps && robot) speed = drivableSpeedMps(wp.speed_mps, robot); // from this waypoint on
    if (i + 1 < wps.length) leg(wp, wps[i + 1]);
  }
  return { distance_m: distance, time_s: robot ? time : undefined };
}

/** The title of a route's speed selector, with the numbers the mission runs with. */
export function speedTitle(robot) {
  const profiles = robot
    ? `conservative ${robot.conservative_speed_mps} m/s, maximum ${robot.maximum_speed_mps} m/s (heats the drivers)`
    : "conservative or maximum (heats the drivers)";
  return `speed profile: ${profiles}, or a number in m/s`;
}
