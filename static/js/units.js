// Units for display only: the mission, the server and every computation stay SI (metres,
// seconds, m/s); a planner used to feet and miles can read lengths and speeds in them. The
// choice is kept in the browser (localStorage) and read by every formatter at call time.

const KEY = "weed.units";
const FT_PER_M = 1 / 0.3048; // international foot [m]
const M_PER_MI = 1609.344; // international mile [m]
const MPH_PER_MPS = 3600 / M_PER_MI;

let imperial = false;
try {
  imperial = globalThis.localStorage?.getItem(KEY) === "imperial";
} catch {
  imperial = false; // no storage (node tests, privacy modes): metric
}

/** True when lengths and speeds are shown in feet, miles and mph. */
export function isImperial() {
  return imperial;
}

/** Choose the display units (true: imperial); remembered in this browser. */
export function setImperial(on) {
  imperial = Boolean(on);
  try {
    globalThis.localStorage?.setItem(KEY, imperial ? "imperial" : "metric");
  } catch {
    /* not remembered: the choice holds for this page */
  }
}

/** A length in metres as text: m or km, or ft or mi (feet below a tenth of a mile). */
export function fmtLength(metres) {
  if (metres === null || metres === undefined || !Number.isFinite(metres)) return "—";
  if (imperial) {
    const miles = metres / M_PER_MI;
    return miles >= 0.1 ? `${miles.toFixed(2)} mi` : `${(metres * FT_PER_M).toFixed(0)} ft`;
  }
  return metres >= 1000 ? `${(metres / 1000).toFixed(2)} km` : `${metres.toFixed(0)} m`;
}

/** A speed in m/s as text: m/s or mph. */
export function fmtSpeed(mps) {
  if (mps === null || mps === undefined || !Number.isFinite(mps)) return "—";
  return imperial ? `${(mps * MPH_PER_MPS).toFixed(1)} mph` : `${mps.toFixed(1)} m/s`;
}
