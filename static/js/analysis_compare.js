// Two campaigns side by side (plan A vs plan B, conservative vs maximum): the headline figures of
// each, the difference, and whether the two success intervals overlap, which is the honest answer
// to "is B really better" with this many runs.

import { fmtDuration, h } from "./dom.js";
import { pct } from "./analysis_api.js";

function label(c) {
  return `${c.name || c.mission_id} · ${c.runs} runs${c.vary.length ? ` · ${c.vary.join(", ")}` : ""}`;
}

function diff(a, b, asPct = true) {
  if (a === null || a === undefined || b === null || b === undefined) return "—";
  const d = b - a;
  const text = asPct ? `${(d * 100).toFixed(1)} pts` : fmtDuration(Math.abs(d));
  return `${d > 0 ? "+" : d < 0 ? "−" : "±"}${asPct ? text.replace("-", "") : text}`;
}

/** A table comparing campaign `a` (pinned) with `b` (shown); onUnpin() drops the pin. */
export function compareView(a, b, onUnpin) {
  const sa = a.summary || {};
  const sb = b.summary || {};
  const ci = (s) => (s.success_ci95 ? `${pct(s.success_ci95[0])} – ${pct(s.success_ci95[1])}` : "—");
  const q = (s, k) => s.sim_time_s?.[k] ?? null;
  const overlap =
    sa.success_ci95 && sb.success_ci95
      ? sa.success_ci95[0] <= sb.success_ci95[1] && sb.success_ci95[0] <= sa.success_ci95[1]
      : null;
  const rows = [
    ["success rate", pct(sa.success_rate), pct(sb.success_rate), diff(sa.success_rate, sb.success_rate)],
    ["95 % interval", ci(sa), ci(sb), overlap === null ? "—" : overlap ? "overlap" : "apart"],
    ["reserve left", pct(sa.within_budget_rate), pct(sb.within_budget_rate), diff(sa.within_budget_rate, sb.within_budget_rate)],
    ["backup route used", pct(sa.route_switch_rate), pct(sb.route_switch_rate), diff(sa.route_switch_rate, sb.route_switch_rate)],
    ["time p50", fmtDuration(q(sa, "p50")), fmtDuration(q(sb, "p50")), diff(q(sa, "p50"), q(sb, "p50"), false)],
    ["time p90", fmtDuration(q(sa, "p90")), fmtDuration(q(sb, "p90")), diff(q(sa, "p90"), q(sb, "p90"), false)],
  ];
  const outcomes = [...new Set([...Object.keys(sa.outcomes || {}), ...Object.keys(sb.outcomes || {})])].sort();
  for (const o of outcomes) {
    const na = sa.outcomes?.[o] ?? 0;
    const nb = sb.outcomes?.[o] ?? 0;
    rows.push([o, `${na} (${pct(sa.runs ? na / sa.runs : null)})`, `${nb} (${pct(sb.runs ? nb / sb.runs : null)})`, ""]);
  }
  const verdict =
    overlap === null
      ? "Both campaigns need a summary to compare."
      : overlap
        ? "The success intervals overlap: with these runs the difference may be chance; run more to tell."
        : `The success intervals do not overlap: ${sb.success_rate > sa.success_rate ? "the shown campaign" : "the pinned campaign"} is more likely to succeed.`;
  return h("div", { class: "compare", id: "campaign-compare-table" },
    h("h3", {}, "Compared with the pinned campaign"),
    h("table", { class: "list compare-table" },
      h("thead", {}, h("tr", {}, h("th", {}, ""), h("th", { title: label(a) }, "pinned"), h("th", { title: label(b) }, "shown"), h("th", {}, "shown − pinned"))),
      h("tbody", {}, rows.map((r) => h("tr", {}, r.map((v, i) => h(i === 0 ? "th" : "td", {}, v)))))),
    h("p", { class: "hint" }, `pinned: ${label(a)}`), h("p", { class: "hint" }, `shown: ${label(b)}`),
    h("p", { class: "verdict" }, verdict),
    h("button", { class: "small", onclick: onUnpin }, "unpin"));
}
