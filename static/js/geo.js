// Geodesy for display: spherical formulas are within centimetres over a few kilometres,
// which is all the editor needs (the server computes the authoritative estimate).

const EARTH_RADIUS_M = 6371008.8; // mean radius [m]
const DEG = Math.PI / 180;

/** Great-circle distance between two {lat, lon} points, metres. */
export function distanceM(a, b) {
  const dLat = (b.lat - a.lat) * DEG;
  const dLon = (b.lon - a.lon) * DEG;
  const s =
    Math.sin(dLat / 2) ** 2 + Math.cos(a.lat * DEG) * Math.cos(b.lat * DEG) * Math.sin(dLon / 2) ** 2;
  return 2 * EARTH_RADIUS_M * Math.asin(Math.min(1, Math.sqrt(s)));
}

/** Initial compass bearing from a to b, degrees clockwise from north in [0, 360). */
export function bearingDeg(a, b) {
  const phi1 = a.lat * DEG;
  const phi2 = b.lat * DEG;
  const dLon = (b.lon - a.lon) * DEG;
  const y = Math.sin(dLon) * Math.cos(phi2);
  const x = Math.cos(phi1) * Math.sin(phi2) - Math.sin(phi1) * Math.cos(phi2) * Math.cos(dLon);
  return ((Math.atan2(y, x) / DEG) % 360 + 360) % 360;
}

/** The point distance_m from p along compass bearing bearing_deg. */
export function destination(p, bearingDegrees, distanceMetres) {
  const delta = distanceMetres / EARTH_RADIUS_M;
  const theta = bearingDegrees * DEG;
  const phi1 = p.lat * DEG;
  const lambda1 = p.lon * DEG;
  const phi2 = Math.asin(
    Math.sin(phi1) * Math.cos(delta) + Math.cos(phi1) * Math.sin(delta) * Math.cos(theta),
  );
  const lambda2 =
    lambda1 +
    Math.atan2(
      Math.sin(theta) * Math.sin(delta) * Math.cos(phi1),
      Math.cos(delta) - Math.sin(phi1) * Math.sin(phi2),
    );
  return { lat: phi2 / DEG, lon: ((lambda2 / DEG + 540) % 360) - 180 };
}

/** A local east/north frame at origin (equirectangular): toEnu and fromEnu in metres. */
export function localFrame(origin) {
  const mPerDegLat = EARTH_RADIUS_M * DEG;
  const mPerDegLon = mPerDegLat * Math.cos(origin.lat * DEG);
  return {
    toEnu: (p) => ({ x: (p.lon - origin.lon) * mPerDegLon, y: (p.lat - origin.lat) * mPerDegLat }),
    fromEnu: (x, y) => ({ lat: origin.lat + y / mPerDegLat, lon: origin.lon + x / mPerDegLon }),
  };
}

/** Length of a polyline of {lat, lon} points, metres. */
export function pathLengthM(points) {
  let total = 0;
  for (let i = 1; i < points.length; i++) total += distanceM(points[i - 1], points[i]);
  return total;
}

/** Index i of the segment (i, i+1) of points nearest to p, in a local frame at p. */
export function nearestSegment(points, p) {
  const frame = localFrame(p);
  let best = -1;
  let bestD2 = Infinity;
  let prev = points.length ? frame.toEnu(points[0]) : null;
  for (let i = 1; i < points.length; i++) {
    const cur = frame.toEnu(points[i]);
    const dx = cur.x - prev.x;
    const dy = cur.y - prev.y;
    const len2 = dx * dx + dy * dy;
    const t = len2 > 0 ? Math.max(0, Math.min(1, -(prev.x * dx + prev.y * dy) / len2)) : 0;
    const qx = prev.x + t * dx;
    const qy = prev.y + t * dy;
    const d2 = qx * qx + qy * qy;
    if (d2 < bestD2) {
      bestD2 = d2;
      best = i - 1;
    }
    prev = cur;
  }
  return best;
}

/** Vertices of a scan sector (or a circle when sweep is 360) around p, as [lat, lon] pairs. */
export function sectorLatLngs(p, radiusM, sweepDeg, centerDeg) {
  const out = [];
  if (sweepDeg >= 360) {
    for (let a = 0; a < 360; a += 15) {
      const q = destination(p, a, radiusM);
      out.push([q.lat, q.lon]);
    }
    return out;
  }
  out.push([p.lat, p.lon]);
  const steps = Math.max(2, Math.ceil(sweepDeg / 15));
  for (let k = 0; k <= steps; k++) {
    const a = centerDeg - sweepDeg / 2 + (sweepDeg * k) / steps;
    const q = destination(p, a, radiusM);
    out.push([q.lat, q.lon]);
  }
  return out;
}

/** Compass degrees (clockwise from north) from ENU yaw (radians, CCW from east). */
export function yawToCompassDeg(yawRad) {
  return ((90 - yawRad / DEG) % 360 + 360) % 360;
}
