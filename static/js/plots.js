// Time plots of a run (uPlot): speed, module angles, driver temperatures, sharing one cursor
// with the time slider.

import uPlot from "/vendor/uplot/dist/uPlot.esm.js";
import { h } from "./dom.js";

const MODULE_COLOURS = ["#1565c0", "#ef6c00", "#2e7d32"];
// Six hues apart, one per driver (module 1 left, right, module 2 left, ...): the former two
// shades of three hues could not be told apart in a legend.
const DRIVER_COLOURS = ["#d32f2f", "#f9a825", "#2e7d32", "#00c8c8", "#1565c0", "#8e24aa"];

/** Turn per-sample rows ([[a,b,c], ...]) or per-channel columns into columns of numbers. */
export function columns(data, length) {
  if (!Array.isArray(data) || data.length === 0) return [];
  if (!Array.isArray(data[0])) return [data];
  if (data[0].length === length) return data; // already one array per channel
  return data[0].map((_, k) => data.map((row) => row[k])); // one row per sample
}

export class RunPlots {
  /** onPick(t_s): the user clicked a plot at time t_s */
  constructor(container, onPick) {
    this.container = container;
    this.onPick = onPick;
    this.plots = [];
  }

  clear() {
    for (const p of this.plots) p.destroy();
    this.plots = [];
    this.container.replaceChildren();
  }

  show(series) {
    this.clear();
    const t = series.t_s || [];
    if (!t.length) {
      this.container.append(h("p", { class: "hint" }, "No time series in this run."));
      return;
    }
    const width = Math.max(260, this.container.clientWidth || 380);
    const sync = uPlot.sync("weed-run");
    const speed = [series.speed_mps || []];
    if (series.derate_factor) speed.push(series.derate_factor);
    const angles = columns(series.module_angles_rad, t.length).map((col) => col.map((v) => (v * 180) / Math.PI));
    const temps = columns(series.driver_temps_c, t.length);
    this._plot("speed", "Speed, m/s", t, speed, [{ label: "speed m/s", stroke: "#1565c0" }, { label: "derate ×", stroke: "#c62828", dash: [4, 4] }], width, sync);
    this._plot("angles", "Module angles, ° (body frame)", t, angles, angles.map((_, k) => ({ label: `module ${k + 1}`, stroke: MODULE_COLOURS[k % 3] })), width, sync);
    this._plot("temps", "Driver temperatures, °C", t, temps, temps.map((_, k) => ({ label: `driver ${k + 1}`, stroke: DRIVER_COLOURS[k % 6] })), width, sync);
  }

  /** Move the cursor of every plot to time t_s. */
  setTime(tS) {
    for (const p of this.plots) {
      const left = p.valToPos(tS, "x");
      if (Number.isFinite(left)) p.setCursor({ left, top: p.bbox.height / (2 * devicePixelRatio) });
    }
  }

  _plot(id, title, t, cols, seriesOpts, width, sync) {
    if (!cols.length) return;
    const box = h("div", { class: "plot", dataset: { plot: id } });
    this.container.append(box);
    const opts = {
      title,
      width,
      height: 150,
      cursor: { sync: { key: sync.key }, drag: { x: false, y: false } },
      legend: { live: true },
      scales: { x: { time: false } },
      axes: [{ label: "t, s", size: 30 }, { size: 44 }],
      series: [{ label: "t s" }, ...cols.map((_, k) => ({ width: 1.5, ...seriesOpts[k] }))],
    };
    const plot = new uPlot(opts, [t, ...cols], box);
    plot.over.addEventListener("click", () => {
      const idx = plot.cursor.idx;
      if (idx !== null && idx !== undefined) this.onPick?.(t[idx]);
    });
    this.plots.push(plot);
  }
}
