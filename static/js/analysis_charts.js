// Small SVG charts of a campaign: completion-time histogram against the budget, outcome bars and
// sensitivity (success rate per bin or choice of a varied key, with its interval). Plain SVG:
// a few dozen bars do not need a plotting library, and the elements stay testable.

import { h } from "./dom.js";
import { pct, wilson } from "./analysis_api.js";
import { outcomeText } from "./outcome.js";

const NS = "http://www.w3.org/2000/svg";
const W = 360;

function s(tag, attrs = {}, ...children) {
  const el = document.createElementNS(NS, tag);
  for (const [k, v] of Object.entries(attrs)) if (v !== undefined && v !== null) el.setAttribute(k, String(v));
  for (const c of children.flat()) if (c !== null && c !== undefined) el.append(c instanceof Node ? c : document.createTextNode(String(c)));
  return el;
}

/** Bin edges for values; the budget widens the axis only when it lies near the data. */
function bins(values, budget, count) {
  const lo = Math.min(...values);
  let hi = Math.max(...values);
  const budgetShown = budget !== null && budget !== undefined && budget <= hi + 0.25 * (hi - lo || hi);
  if (budgetShown) hi = Math.max(hi, budget);
  if (hi <= lo) hi = lo + 1;
  const width = (hi - lo) / count;
  const counts = new Array(count).fill(0);
  for (const v of values) counts[Math.min(count - 1, Math.floor((v - lo) / width))] += 1;
  return { lo, hi, width, counts, budgetShown };
}

/** Histogram of the completed runs' simulated time, with the mission's time budget as a line. */
export function timeHistogram(times, budgetS, { title = "Completion time of completed runs" } = {}) {
  const box = h("figure", { class: "chart", dataset: { chart: "time" } }, h("figcaption", {}, title));
  if (!times.length) {
    box.append(h("p", { class: "hint" }, "No run completed."));
    return box;
  }
  const H = 140;
  const pad = { l: 30, r: 8, t: 8, b: 26 };
  const { lo, hi, width, counts, budgetShown } = bins(times, budgetS, Math.min(24, Math.max(6, Math.ceil(Math.sqrt(times.length)))));
  const top = Math.max(...counts);
  const x = (v) => pad.l + ((v - lo) / (hi - lo)) * (W - pad.l - pad.r);
  const y = (n) => H - pad.b - (n / top) * (H - pad.t - pad.b);
  const svg = s("svg", { viewBox: `0 0 ${W} ${H}`, width: "100%", role: "img", "aria-label": title });
  counts.forEach((n, i) => {
    const x0 = x(lo + i * width);
    const x1 = x(lo + (i + 1) * width);
    const over = budgetS !== null && budgetS !== undefined && lo + i * width >= budgetS;
    svg.append(s("rect", { class: over ? "cbar over" : "cbar", x: x0 + 0.5, y: y(n), width: Math.max(0.5, x1 - x0 - 1), height: H - pad.b - y(n) }, s("title", {}, `${n} runs, ${(lo + i * width).toFixed(0)}–${(lo + (i + 1) * width).toFixed(0)} s`)));
  });
  svg.append(s("line", { class: "axis", x1: pad.l, x2: W - pad.r, y1: H - pad.b, y2: H - pad.b }));
  svg.append(s("text", { class: "tick", x: pad.l, y: H - 10 }, `${lo.toFixed(0)} s`));
  svg.append(s("text", { class: "tick", x: W - pad.r, y: H - 10, "text-anchor": "end" }, `${hi.toFixed(0)} s`));
  svg.append(s("text", { class: "tick", x: pad.l - 4, y: pad.t + 8, "text-anchor": "end" }, String(top)));
  if (budgetShown) {
    const bx = x(budgetS);
    svg.append(s("line", { class: "budget", x1: bx, x2: bx, y1: pad.t, y2: H - pad.b, "data-budget": budgetS }));
    svg.append(s("text", { class: "tick budget-label", x: bx - 3, y: pad.t + 8, "text-anchor": "end" }, `budget ${budgetS.toFixed(0)} s`));
  } else if (budgetS !== null && budgetS !== undefined) {
    // Far beyond every run: say so instead of squeezing the runs into the first bar.
    svg.append(s("text", { class: "tick budget-label", x: W - pad.r, y: pad.t + 8, "text-anchor": "end", "data-budget": budgetS }, `budget ${budgetS.toFixed(0)} s →`));
  }
  box.append(svg);
  return box;
}

/** Horizontal bars: [{label, count}] as shares of `total`. */
export function outcomeBars(outcomes, total) {
  const entries = Object.entries(outcomes || {}).sort((a, b) => b[1] - a[1]);
  const box = h("figure", { class: "chart", dataset: { chart: "outcomes" } }, h("figcaption", {}, "Outcomes"));
  box.append(
    h("table", { class: "bars" }, h("tbody", {}, entries.map(([label, n]) =>
      h("tr", { dataset: { outcome: label } },
        h("td", { class: "bar-label" }, outcomeText(label)),
        h("td", { class: "bar-cell" }, h("span", { class: `hbar ${label === "completed" ? "ok" : "bad"}`, style: { width: `${total ? (100 * n) / total : 0}%` } })),
        h("td", { class: "num" }, `${n} (${pct(total ? n / total : null)})`),
      )))),
  );
  return box;
}

/** Success rate per bin or choice of one varied key, each with its 95 % Wilson interval. */
export function sensitivityChart(key, points) {
  const box = h("figure", { class: "chart", dataset: { chart: "sensitivity", key } }, h("figcaption", {}, `Success rate by ${key}`));
  if (!points?.length) {
    box.append(h("p", { class: "hint" }, "No runs yet."));
    return box;
  }
  const H = 130;
  const pad = { l: 34, r: 8, t: 8, b: 30 };
  const n = points.length;
  const slot = (W - pad.l - pad.r) / n;
  const y = (r) => H - pad.b - r * (H - pad.t - pad.b);
  const svg = s("svg", { viewBox: `0 0 ${W} ${H}`, width: "100%", role: "img", "aria-label": `success rate by ${key}` });
  for (const r of [0, 0.5, 1]) {
    svg.append(s("line", { class: "grid", x1: pad.l, x2: W - pad.r, y1: y(r), y2: y(r) }));
    svg.append(s("text", { class: "tick", x: pad.l - 4, y: y(r) + 3, "text-anchor": "end" }, `${r * 100}%`));
  }
  points.forEach((p, i) => {
    const label = p.bin ?? p.value;
    const text = Array.isArray(label) ? `${fmtNum(label[0])}–${fmtNum(label[1])}` : fmtNum(label);
    const rate = p.success_rate ?? 0;
    const x0 = pad.l + i * slot + slot * 0.2;
    const ci = wilson(Math.round(rate * p.runs), p.runs);
    svg.append(s("rect", { class: "cbar", x: x0, y: y(rate), width: slot * 0.6, height: H - pad.b - y(rate), "data-rate": rate }, s("title", {}, `${text}: ${pct(rate)} of ${p.runs} runs`)));
    if (ci) svg.append(s("line", { class: "ci", x1: x0 + slot * 0.3, x2: x0 + slot * 0.3, y1: y(ci[0]), y2: y(ci[1]) }));
    svg.append(s("text", { class: "tick", x: x0 + slot * 0.3, y: H - 16, "text-anchor": "middle" }, text));
    svg.append(s("text", { class: "tick muted", x: x0 + slot * 0.3, y: H - 4, "text-anchor": "middle" }, `n=${p.runs}`));
  });
  box.append(svg);
  return box;
}

function fmtNum(v) {
  if (typeof v !== "number") return String(v);
  return Math.abs(v) >= 100 || Number.isInteger(v) ? v.toFixed(0) : v.toPrecision(2);
}
