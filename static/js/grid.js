// The offline base layer: a metric grid anchored at the mission origin, drawn on one canvas.
// Line spacing follows the zoom (1-2-5 steps) so lines stay 60-150 px apart; labels give
// metres east and north of the origin, so the map is readable with no imagery at all.

import { localFrame } from "./geo.js";

const L = window.L;
const NICE_STEPS_M = [1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000, 10000, 20000, 50000];

/** Grid spacing in metres for a map scale of metres_per_pixel, aiming at ~90 px. */
export function gridStepM(metresPerPixel) {
  const wanted = metresPerPixel * 90;
  return NICE_STEPS_M.find((s) => s >= wanted) ?? NICE_STEPS_M.at(-1);
}

function label(valueM, positive, negative) {
  if (valueM === 0) return "0";
  const abs = Math.abs(valueM);
  const text = abs >= 1000 ? `${abs / 1000} km` : `${abs} m`;
  return `${text} ${valueM > 0 ? positive : negative}`;
}

export const MetricGrid = L.Layer.extend({
  options: { pane: "gridPane", origin: { lat: 0, lon: 0 } },

  initialize(options) {
    L.setOptions(this, options);
    this._origin = this.options.origin;
  },

  setOrigin(origin) {
    this._origin = origin;
    if (this._map) this._redraw();
  },

  onAdd(map) {
    if (!map.getPane("gridPane")) {
      const pane = map.createPane("gridPane");
      pane.style.zIndex = 150;
      pane.style.pointerEvents = "none";
    }
    this._canvas = L.DomUtil.create("canvas", "metric-grid");
    this.getPane().appendChild(this._canvas);
    map.on("move resize zoomend viewreset", this._redraw, this);
    map.on("zoomstart", this._hide, this);
    this._redraw();
  },

  onRemove(map) {
    map.off("move resize zoomend viewreset", this._redraw, this);
    map.off("zoomstart", this._hide, this);
    this._canvas.remove();
  },

  _hide() {
    this._canvas.style.visibility = "hidden";
  },

  _redraw() {
    const map = this._map;
    if (!map) return;
    const size = map.getSize();
    const ratio = window.devicePixelRatio || 1;
    const canvas = this._canvas;
    canvas.style.visibility = "visible";
    canvas.width = size.x * ratio;
    canvas.height = size.y * ratio;
    canvas.style.width = `${size.x}px`;
    canvas.style.height = `${size.y}px`;
    // Keep the canvas fixed over the viewport while the map pane moves under it.
    L.DomUtil.setPosition(canvas, map.containerPointToLayerPoint([0, 0]));
    const ctx = canvas.getContext("2d");
    ctx.setTransform(ratio, 0, 0, ratio, 0, 0);
    ctx.clearRect(0, 0, size.x, size.y);

    const frame = localFrame(this._origin);
    const bounds = map.getBounds();
    const sw = frame.toEnu({ lat: bounds.getSouth(), lon: bounds.getWest() });
    const ne = frame.toEnu({ lat: bounds.getNorth(), lon: bounds.getEast() });
    const metresPerPixel = (ne.x - sw.x) / size.x;
    if (!(metresPerPixel > 0)) return;
    const step = gridStepM(metresPerPixel);
    const toPx = (x, y) => {
      const ll = frame.fromEnu(x, y);
      return map.latLngToContainerPoint([ll.lat, ll.lon]);
    };

    ctx.font = "11px system-ui, sans-serif";
    ctx.textBaseline = "top";
    const x0 = Math.floor(sw.x / step) * step;
    const y0 = Math.floor(sw.y / step) * step;
    for (let x = x0; x <= ne.x + step; x += step) {
      const major = Math.round(x / step) % 5 === 0;
      const a = toPx(x, sw.y - step);
      const b = toPx(x, ne.y + step);
      this._line(ctx, a, b, x === 0 ? "#6b7f94" : major ? "#b3c0cc" : "#d6dde4", x === 0 ? 1.5 : 1);
      const top = toPx(x, ne.y);
      ctx.fillStyle = "#56697d";
      ctx.fillText(label(x, "E", "W"), top.x + 3, 3);
    }
    for (let y = y0; y <= ne.y + step; y += step) {
      const major = Math.round(y / step) % 5 === 0;
      const a = toPx(sw.x - step, y);
      const b = toPx(ne.x + step, y);
      this._line(ctx, a, b, y === 0 ? "#6b7f94" : major ? "#b3c0cc" : "#d6dde4", y === 0 ? 1.5 : 1);
      const left = toPx(sw.x, y);
      ctx.fillStyle = "#56697d";
      ctx.fillText(label(y, "N", "S"), 3, left.y + 2);
    }
    const o = toPx(0, 0);
    ctx.strokeStyle = "#34495e";
    ctx.lineWidth = 1.5;
    ctx.beginPath();
    ctx.arc(o.x, o.y, 5, 0, 2 * Math.PI);
    ctx.stroke();
    this._step = step;
  },

  _line(ctx, a, b, colour, width) {
    ctx.strokeStyle = colour;
    ctx.lineWidth = width;
    ctx.beginPath();
    ctx.moveTo(a.x, a.y);
    ctx.lineTo(b.x, b.y);
    ctx.stroke();
  },

  /** The grid spacing in metres at the current zoom. */
  get stepM() {
    return this._step;
  },
});
