// A run on the map, as the paper's Figure 17 shows it: the planned routes against the actual
// track, event markers with popups, and a robot marker that follows the time slider.

import { escapeHtml } from "./dom.js";
import { yawToCompassDeg } from "./geo.js";
import { routeColour } from "./routes.js";

const L = window.L;

// Categories the server assigns (properties.category), then patterns for other logs' kinds.
const CATEGORY_STYLES = {
  start: ["start", "▶", "mission start"],
  end: ["end", "■", "mission end"],
  route_switch: ["switch", "⇄", "route switch"],
  avoidance: ["avoid", "↯", "avoidance"],
  scan: ["scan", "⟳", "scan"],
  target: ["target", "◎", "target identified"],
  derating: ["derate", "♨", "derating"],
  failure: ["failure", "✕", "failure"],
};

const EVENT_STYLES = [
  [/switch|backup/i, "switch", "⇄", "route switch"],
  [/avoid|obstacle/i, "avoid", "↯", "avoidance"],
  [/target|identif/i, "target", "◎", "target identified"],
  [/scan/i, "scan", "⟳", "scan"],
  [/derat|therm|temp|overheat/i, "derate", "♨", "derating"],
  [/fail|disabl|shutdown|abort|stall|hazard/i, "failure", "✕", "failure"],
  [/waypoint|reach/i, "waypoint", "•", "waypoint reached"],
];

/** Classify an event by its kind text: [css class, glyph, label]. */
export function eventStyle(kind, category) {
  if (category && CATEGORY_STYLES[category]) return CATEGORY_STYLES[category];
  for (const [re, cls, glyph, label] of EVENT_STYLES) if (re.test(kind || "")) return [cls, glyph, label];
  return ["other", "·", kind || "event"];
}

export class RunOverlay {
  constructor(map) {
    this.map = map;
    if (!map.getPane("runPane")) map.createPane("runPane").style.zIndex = 460;
    this.layer = L.layerGroup();
    this.robot = null;
    this.track = null;
    this.events = [];
    this.pictureAt = null; // (t_s) => the camera picture nearest that time, or null
    this.knownWorld = null; // () => ids of world items the mission under edit draws itself
    this.worldItems = 0;
  }

  clear() {
    this.events = [];
    this.layer.clearLayers();
    this.layer.remove();
    this.robot = null;
    this.track = null;
  }

  setVisible(visible) {
    if (visible) this.layer.addTo(this.map);
    else this.layer.remove();
  }

  /** Draw trajectory GeoJSON and keep the dense track for the slider. */
  show(geojson, track) {
    this.clear();
    this.layer.addTo(this.map);
    const features = geojson?.features ?? [];
    const eventCounts = {};
    const stacked = new Map(); // "lat,lon" at ~1 m -> events already drawn there
    this.events = [];
    this.worldItems = 0;
    for (const f of features) {
      const props = f.properties || {};
      const geom = f.geometry;
      if (!geom) continue;
      if (geom.type === "LineString" && props.role === "route") {
        const r = Number(props.priority ?? 0);
        L.polyline(geom.coordinates.map(([lon, lat]) => [lat, lon]), { pane: "runPane", color: routeColour(r), weight: 2, opacity: 0.6, dashArray: "6 6", interactive: false }).addTo(this.layer);
      } else if (props.role === "world_obstacle" || props.role === "world_hazard") {
        // The run's own world: a campaign's random obstacles are in no mission on the map.
        if (this.knownWorld?.().has(props.id)) continue;
        this._worldItem(geom, props);
      } else if (geom.type === "LineString" && props.role === "track_estimate") {
        L.polyline(geom.coordinates.map(([lon, lat]) => [lat, lon]), { pane: "runPane", color: "#78909c", weight: 1.5, opacity: 0.8, dashArray: "2 4", className: "run-estimate" })
          .bindTooltip("the robot's own estimate of its track (GPS + odometry)")
          .addTo(this.layer);
      } else if (geom.type === "LineString") {
        L.polyline(geom.coordinates.map(([lon, lat]) => [lat, lon]), { pane: "runPane", color: "#111", weight: 3, opacity: 0.85, className: "run-track" })
          .bindTooltip("actual track")
          .addTo(this.layer);
      } else if (geom.type === "Point") {
        const [lon, lat] = geom.coordinates;
        const kind = props.kind || props.role || "event";
        const [cls, glyph, label] = eventStyle(kind, props.category);
        eventCounts[label] = (eventCounts[label] || 0) + 1;
        // Events at one spot (a scan and the target it found, a stall and the switch it caused)
        // fan out sideways instead of stacking, so each icon can be seen and clicked.
        const spot = `${lat.toFixed(5)},${lon.toFixed(5)}`;
        const k = stacked.get(spot) ?? 0;
        stacked.set(spot, k + 1);
        const icon = L.divIcon({ className: `event-icon ev-${cls}`, html: `<span>${glyph}</span>`, iconSize: [20, 20], iconAnchor: [10 - 22 * k, 10] });
        const time = Number.isFinite(props.t_s) ? `t = ${props.t_s.toFixed(1)} s` : "";
        const text = `<strong>${label}</strong><br>${time}<br>${escapeHtml(props.message || "")}`;
        // Built when opened: the run's camera pictures arrive after its events.
        const marker = L.marker([lat, lon], { icon, pane: "runPane", keyboard: false })
          .bindPopup(() => this._popup(text, props.t_s), { maxWidth: 280 })
          .addTo(this.layer);
        this.events.push({ t_s: props.t_s, label, cls, glyph, message: props.message || "", marker });
      }
    }
    const first = track?.lat?.findIndex((v, i) => Number.isFinite(v) && Number.isFinite(track.lon[i])) ?? -1;
    if (first >= 0) {
      this.track = track;
      const icon = L.divIcon({ className: "robot-icon", html: '<span class="robot-arrow">▲</span>', iconSize: [26, 26] });
      this.robot = L.marker([track.lat[first], track.lon[first]], { icon, pane: "runPane", interactive: false, keyboard: false }).addTo(this.layer);
      this.setIndex(0);
    }
    return eventCounts;
  }

  /** Draw a world item of the run that the mission under edit does not have. */
  _worldItem(geom, props) {
    const hazard = props.role === "world_hazard";
    const style = { pane: "runPane", color: hazard ? "#ad1457" : "#7b1fa2", weight: 2, dashArray: hazard ? "2 5" : "3 4", fillColor: hazard ? "#f06292" : "#ba68c8", fillOpacity: 0.35, className: "run-world" };
    const ring = (geom.type === "Polygon" ? geom.coordinates[0] : geom.coordinates).map(([lon, lat]) => [lat, lon]);
    const layer = geom.type === "Polygon" ? L.polygon(ring, style) : L.polyline(ring, { ...style, weight: 4 });
    const what = `${props.kind || (hazard ? "hazard" : "obstacle")} ${props.name || props.id}`;
    layer.bindTooltip(escapeHtml(`${what} — world of this run only (e.g. a campaign's random obstacle)`), { sticky: true }).addTo(this.layer);
    this.worldItems += 1;
  }

  /** An event's popup: its text, and the camera picture taken nearest its time, if any. */
  _popup(text, tS) {
    const el = document.createElement("div");
    el.className = "event-popup";
    el.innerHTML = text;
    const im = Number.isFinite(tS) ? this.pictureAt?.(tS) : null;
    if (im) {
      const link = document.createElement("a");
      link.className = "event-picture";
      link.href = im.url;
      link.target = "_blank";
      link.rel = "noopener";
      link.title = "open the full picture";
      const img = document.createElement("img");
      img.src = im.url;
      img.alt = `camera at ${im.t_s} s`;
      const caption = document.createElement("div");
      const dt = im.t_s - tS;
      caption.textContent = `camera, t = ${im.t_s.toFixed(1)} s (${dt >= 0 ? "+" : "−"}${Math.abs(dt).toFixed(1)} s)`;
      link.append(img);
      el.append(link, caption);
    }
    return el;
  }

  bounds() {
    const b = L.latLngBounds([]);
    this.layer.eachLayer((l) => (l.getBounds ? b.extend(l.getBounds()) : l.getLatLng && b.extend(l.getLatLng())));
    return b.isValid() ? b : null;
  }

  /** Index of the track sample at or before t_s. */
  indexAt(tS) {
    const t = this.track?.t_s ?? [];
    let lo = 0;
    let hi = t.length - 1;
    while (lo < hi) {
      const mid = (lo + hi + 1) >> 1;
      if (t[mid] <= tS) lo = mid;
      else hi = mid - 1;
    }
    return lo;
  }

  setIndex(i) {
    if (!this.robot || !this.track) return null;
    const { lat, lon, yaw_rad: yaw, t_s: t } = this.track;
    // Samples without a position (a GPS-only gap) keep the robot where it was last seen.
    let k = i;
    while (k > 0 && !(Number.isFinite(lat[k]) && Number.isFinite(lon[k]))) k--;
    if (Number.isFinite(lat[k]) && Number.isFinite(lon[k])) this.robot.setLatLng([lat[k], lon[k]]);
    const el = this.robot.getElement()?.querySelector(".robot-arrow");
    const heading = yaw && Number.isFinite(yaw[i]) ? yawToCompassDeg(yaw[i]) : 0;
    if (el) el.style.transform = `rotate(${heading}deg)`;
    return { t_s: t[i], heading_deg: heading, lat: lat[i], lon: lon[i] };
  }
}

