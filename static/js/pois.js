// Points of interest: places an imported file marked that are not on a route (a GPX waypoint
// 12 km away, a KML pin). They are shown on the map, never driven to; the user can turn one
// into a scan stop on the route being edited. The edit is pure, like those in edits.js.

import { escapeHtml } from "./dom.js";

const L = window.L;

/** Metres between two positions (equirectangular: plenty at mission scale). */
function metres(a, b) {
  const k = Math.cos(((a.lat + b.lat) / 2) * (Math.PI / 180));
  const dx = (b.lon - a.lon) * k * 111320;
  const dy = (b.lat - a.lat) * 110540;
  return Math.hypot(dx, dy);
}

/** The index a new waypoint at p takes in a route: after the start of the nearest leg. */
function insertIndex(waypoints, p) {
  if (waypoints.length < 2) return waypoints.length;
  let best = 0;
  let bestD = Infinity;
  for (let i = 0; i + 1 < waypoints.length; i += 1) {
    const a = waypoints[i];
    const b = waypoints[i + 1];
    // distance from p to the leg a-b, in a local metric frame around a
    const bx = metres(a, { lat: a.lat, lon: b.lon }) * Math.sign(b.lon - a.lon);
    const by = metres(a, { lat: b.lat, lon: a.lon }) * Math.sign(b.lat - a.lat);
    const px = metres(a, { lat: a.lat, lon: p.lon }) * Math.sign(p.lon - a.lon);
    const py = metres(a, { lat: p.lat, lon: a.lon }) * Math.sign(p.lat - a.lat);
    const len2 = bx * bx + by * by;
    const t = len2 === 0 ? 0 : Math.max(0, Math.min(1, (px * bx + py * by) / len2));
    const d = Math.hypot(px - t * bx, py - t * by);
    if (d < bestD) {
      best = i + 1;
      bestD = d;
    }
  }
  return best;
}

/** Turn point of interest `id` into a scanning waypoint of route `r` (a new mission). */
export function poiToScanStop(mission, id, r) {
  const pois = mission.points_of_interest || [];
  const poi = pois.find((p) => p.id === id);
  const route = mission.routes[r];
  if (!poi || !route) return mission;
  const wp = { lat: poi.lat, lon: poi.lon, name: poi.name || poi.id, scan: poi.scan || { sweep_deg: 360, rate_deg_s: 30 } };
  const at = insertIndex(route.waypoints, poi);
  const waypoints = [...route.waypoints.slice(0, at), wp, ...route.waypoints.slice(at)];
  const routes = mission.routes.map((x, k) => (k === r ? { ...x, waypoints } : x));
  return { ...mission, routes, points_of_interest: pois.filter((p) => p.id !== id) };
}

/** The map layer of points of interest, with a "make a scan stop" button in each popup. */
export class PoiLayer {
  constructor(map, { onMakeStop }) {
    this.group = L.layerGroup().addTo(map);
    this.onMakeStop = onMakeStop;
    this.shown = null;
  }

  update(mission) {
    const pois = mission.points_of_interest || [];
    if (pois === this.shown) return; // unchanged list: keep the markers (and an open popup)
    this.shown = pois;
    this.group.clearLayers();
    for (const poi of pois) {
      const icon = L.divIcon({ className: "poi-icon", html: `<span data-poi="${escapeHtml(poi.id)}">⚑</span>`, iconSize: [20, 20] });
      const marker = L.marker([poi.lat, poi.lon], { icon, keyboard: false, title: `${poi.name || poi.id} — point of interest` });
      const button = document.createElement("button");
      button.className = "poi-make-stop";
      button.textContent = "Make a scan stop on this route";
      button.addEventListener("click", () => {
        marker.closePopup();
        this.onMakeStop(poi.id);
      });
      const body = document.createElement("div");
      body.innerHTML = `<strong>${escapeHtml(poi.name || poi.id)}</strong><br><span class="hint">point of interest from the imported file: shown, not driven to</span><br>`;
      body.append(button);
      marker.bindPopup(body);
      marker.addTo(this.group);
    }
  }
}
