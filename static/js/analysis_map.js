// Where a campaign's failed runs ended, as a map layer clustered on a screen grid: points closer
// than CELL_PX at the current zoom become one marker with their count and reasons, re-grouped on
// every zoom. A grid is enough for a few thousand points and needs no clustering library.

import { escapeHtml } from "./dom.js";
import { outcomeText, rowOutcome } from "./outcome.js";

const L = window.L;
const CELL_PX = 44;
const REASON_COLOURS = { blocked: "#c62828", overheated: "#ef6c00", budget: "#6a1b9a", disabled: "#37474f", error: "#000000" };

function colour(reason) {
  return REASON_COLOURS[reason] || "#ad1457";
}

export class FailureLayer {
  /** onReplay(index): the user asked to replay a failed run from its marker. */
  constructor(map, onReplay) {
    this.map = map;
    this.onReplay = onReplay;
    this.group = L.layerGroup();
    this.features = [];
    this.visible = false;
    this._redraw = () => this.draw();
    map.on("zoomend", this._redraw);
  }

  /** Show the GeoJSON of /api/campaigns/{id}/failures (replaces what was shown). */
  setData(collection) {
    this.features = collection?.features ?? [];
    this.draw();
  }

  setVisible(on) {
    this.visible = on;
    if (on) this.group.addTo(this.map);
    else this.group.remove();
  }

  bounds() {
    if (!this.features.length) return null;
    return L.latLngBounds(this.features.map((f) => [f.geometry.coordinates[1], f.geometry.coordinates[0]]));
  }

  clear() {
    this.features = [];
    this.group.clearLayers();
  }

  /** Group the points by screen cell at this zoom and draw one marker per group. */
  draw() {
    this.group.clearLayers();
    const zoom = this.map.getZoom();
    const cells = new Map();
    for (const f of this.features) {
      const [lon, lat] = f.geometry.coordinates;
      const p = this.map.project([lat, lon], zoom);
      const key = `${Math.floor(p.x / CELL_PX)}:${Math.floor(p.y / CELL_PX)}`;
      const cell = cells.get(key) ?? { lat: 0, lon: 0, items: [] };
      cell.lat += lat;
      cell.lon += lon;
      cell.items.push(f.properties);
      cells.set(key, cell);
    }
    for (const cell of cells.values()) this.group.addLayer(this._marker(cell));
  }

  _marker(cell) {
    const n = cell.items.length;
    const at = [cell.lat / n, cell.lon / n];
    const reasons = {};
    for (const p of cell.items) reasons[p.reason || p.status] = (reasons[p.reason || p.status] || 0) + 1;
    const top = Object.entries(reasons).sort((a, b) => b[1] - a[1]);
    const size = Math.round(18 + Math.min(22, 6 * Math.log2(n)));
    const icon = L.divIcon({
      className: "failure-cluster",
      html: `<span style="background:${colour(top[0][0])};width:${size}px;height:${size}px;line-height:${size}px" data-count="${n}">${n}</span>`,
      iconSize: [size, size],
    });
    const marker = L.marker(at, { icon, keyboard: false, title: `${n} failed run${n === 1 ? "" : "s"}` });
    const lines = top.map(([r, k]) => `${escapeHtml(r)}: ${k}`).join("<br>");
    marker.bindTooltip(`<b>${n} failed run${n === 1 ? "" : "s"} ended here</b><br>${lines}`);
    if (n === 1) {
      const p = cell.items[0];
      const popup = document.createElement("div");
      popup.innerHTML = `<b>run ${p.index}</b> (seed ${p.seed}): ${escapeHtml(outcomeText(rowOutcome(p)))} at t = ${Math.round(p.sim_time_s)} s<br>`;
      const button = document.createElement("button");
      button.textContent = "▶ replay this run";
      button.className = "failure-replay";
      button.onclick = () => this.onReplay?.(p.index);
      popup.append(button);
      marker.bindPopup(popup);
    } else {
      marker.on("click", () => this.map.setView(at, Math.min(this.map.getMaxZoom(), this.map.getZoom() + 2)));
    }
    return marker;
  }
}
