// The measuring tool (M, or "Measure from here" in the map's menu): a line from a first click
// that follows the pointer with its length and compass bearing, fixed by a second click; a
// third click starts a new one. Display only: nothing is added to the mission.

import { fmtDistance } from "./dom.js";
import { bearingDeg, distanceM } from "./geo.js";
import { fmtBearing } from "./legs.js";

const L = window.L;

/** The label of a measured line from a to b ({lat, lon}): length · bearing. */
export function measureText(a, b) {
  return `${fmtDistance(distanceM(a, b))} · ${fmtBearing(bearingDeg(a, b))}`;
}

export class Measure {
  constructor(map) {
    this.map = map;
    this.layer = L.layerGroup().addTo(map);
    this.start = null; // {lat, lon} while measuring
    this.end = null;
    this.line = null;
    this.label = null;
    this._onMove = (e) => this._update({ lat: e.latlng.lat, lon: e.latlng.lng });
  }

  /** A click of the tool: the first sets the start, the second the end, the next starts anew. */
  click(latlng) {
    const p = { lat: latlng.lat, lon: latlng.lng };
    if (!this.start || this.end) return this.from(p);
    this.end = p;
    this.map.off("mousemove", this._onMove);
    this._update(p);
    return this.text();
  }

  /** Start measuring from p; the line follows the pointer until the next click. */
  from(p) {
    this.clear();
    this.start = p;
    this.line = L.polyline([[p.lat, p.lon], [p.lat, p.lon]], { color: "#d81b60", weight: 2.5, dashArray: "6 4", interactive: false }).addTo(this.layer);
    // A marker with a text icon, not a permanent tooltip: a layer group's clearLayers left
    // the tooltip's element on the map.
    this.label = L.marker([p.lat, p.lon], { icon: this._icon("click the end point"), interactive: false, keyboard: false }).addTo(this.layer);
    this.map.on("mousemove", this._onMove);
    return null;
  }

  /** The current reading, or null before an end is known. */
  text() {
    return this._text ?? null;
  }

  clear() {
    this.map.off("mousemove", this._onMove);
    this.layer.clearLayers();
    this.start = null;
    this.end = null;
    this.line = null;
    this.label = null;
    this._text = null;
  }

  _update(p) {
    if (!this.start || !this.line) return;
    this.line.setLatLngs([[this.start.lat, this.start.lon], [p.lat, p.lon]]);
    this._text = measureText(this.start, p);
    this.label.setLatLng([p.lat, p.lon]);
    const el = this.label.getElement()?.querySelector(".measure-label");
    if (el) el.textContent = this._text;
  }

  _icon(text) {
    const span = document.createElement("span");
    span.className = "measure-label";
    span.textContent = text;
    return L.divIcon({ className: "measure-icon", html: span.outerHTML, iconSize: null, iconAnchor: [-12, 10] });
  }
}
