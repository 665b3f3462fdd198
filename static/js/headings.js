// Heading modes as short text for the waypoint table ("hold 90", "track +10", "spin 30",
// "pan 45/8", "look 51.18,-2.03") and back. Compass degrees, clockwise from north.

/** Describe a heading mode as table text; "" for the route default. */
export function headingText(heading) {
  if (!heading) return "";
  switch (heading.mode) {
    case "along_track":
      return heading.offset_deg ? `track ${heading.offset_deg > 0 ? "+" : ""}${heading.offset_deg}` : "track";
    case "hold":
      return `hold ${heading.heading_deg}`;
    case "spin":
      return `spin ${heading.rate_deg_s ?? 30}`;
    case "pan":
      return `pan ${heading.amplitude_deg ?? 45}/${heading.period_s ?? 8}`;
    case "look_at":
      return `look ${heading.lat.toFixed(6)},${heading.lon.toFixed(6)}`;
    default:
      return heading.mode;
  }
}

/** Parse table text into a heading mode; returns {heading} or {error}. "" means route default. */
export function parseHeading(text) {
  const t = text.trim().toLowerCase();
  if (!t) return { heading: undefined };
  const num = (s) => (s === undefined || s === "" ? NaN : Number(s));
  const [word, rest = ""] = t.split(/\s+/, 2);
  if (/^[0-9.]+$/.test(word)) return parseHeading(`hold ${word}`);
  if (word === "track" || word === "along_track") {
    const offset = rest ? num(rest) : 0;
    if (!Number.isFinite(offset) || offset < -180 || offset > 180) return { error: "track offset must be -180..180" };
    return { heading: { mode: "along_track", offset_deg: offset } };
  }
  if (word === "hold") {
    const deg = num(rest);
    if (!Number.isFinite(deg)) return { error: "hold needs a compass heading, e.g. hold 90" };
    return { heading: { mode: "hold", heading_deg: ((deg % 360) + 360) % 360 } };
  }
  if (word === "spin") {
    const rate = rest ? num(rest) : 30;
    if (!Number.isFinite(rate) || Math.abs(rate) > 360) return { error: "spin rate must be -360..360 deg/s" };
    return { heading: { mode: "spin", rate_deg_s: rate } };
  }
  if (word === "pan") {
    const [amp, period] = rest.split("/");
    const a = amp ? num(amp) : 45;
    const p = period ? num(period) : 8;
    if (!(a > 0 && a <= 180) || !(p > 0)) return { error: "pan needs amplitude 0..180 deg and a period > 0 s, e.g. pan 45/8" };
    return { heading: { mode: "pan", amplitude_deg: a, period_s: p } };
  }
  if (word === "look" || word === "look_at") {
    const [lat, lon] = rest.split(",").map(num);
    if (!(Math.abs(lat) <= 90 && Math.abs(lon) <= 180)) return { error: "look needs lat,lon, e.g. look 51.18,-2.03" };
    return { heading: { mode: "look_at", lat, lon } };
  }
  return { error: "heading: use track [offset], hold DEG, spin RATE, pan AMP/PERIOD or look LAT,LON" };
}
