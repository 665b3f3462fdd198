// The sortable table of a campaign's runs: click a heading to sort (again to reverse); each row
// has "replay this run". Only the first PAGE rows are drawn until the user asks for more, so a
// 5000-run campaign does not stall the page.

import { fmt, h, setChildren } from "./dom.js";
import { outcomeText, rowOutcome } from "./outcome.js";

const PAGE = 200;

const COLUMNS = [
  { key: "index", label: "run", num: true },
  { key: "seed", label: "seed", num: true },
  { key: "outcome", label: "outcome" },
  { key: "sim_time_s", label: "time s", num: true, digits: 0 },
  { key: "distance_m", label: "dist m", num: true, digits: 0 },
  { key: "route_switches", label: "switches", num: true },
  { key: "peak_driver_c", label: "peak °C", num: true, digits: 1 },
];

function outcome(row) {
  return outcomeText(rowOutcome(row));
}

/** What a column sorts by: the shown value, but outcomes rank every failure before success,
 *  so the first click on "outcome" (ascending) puts the runs worth a look on top. */
export function sortValue(row, key) {
  if (key === "outcome") return `${row.status === "completed" ? 1 : 0}:${outcome(row)}`;
  return key.startsWith("param:") ? row.params?.[key.slice(6)] : row[key];
}

/** The rows sorted by key (dir 1 ascending, -1 descending), ties and blanks by run index. */
export function sortRuns(rows, key, dir) {
  return [...rows].sort((a, b) => {
    const x = sortValue(a, key);
    const y = sortValue(b, key);
    if (x === y) return a.index - b.index;
    if (x === undefined || x === null) return 1;
    if (y === undefined || y === null) return -1;
    return (x < y ? -1 : 1) * dir;
  });
}

/** Digits for a varied key's column: none when every run drew a whole number (a count such as
 *  world.unknown_obstacles reads "3", not "3.00"), else two. */
export function paramDigits(rows, key) {
  const values = rows.map((r) => r.params?.[key]).filter((v) => typeof v === "number");
  return values.length && values.every(Number.isInteger) ? 0 : 2;
}

export class RunsTable {
  /** onReplay(index): replay that run with its log. */
  constructor(container, onReplay) {
    this.container = container;
    this.onReplay = onReplay;
    this.rows = [];
    this.keys = [];
    this.sort = { key: "index", dir: 1 };
    this.shown = PAGE;
  }

  /** Show these rows (the /runs answer) with one column per varied key. */
  show(rows, keys) {
    this.rows = rows.map((r) => ({ ...r, outcome: outcome(r) }));
    this.keys = keys;
    this.shown = PAGE;
    this.render();
  }

  sortBy(key) {
    this.sort = { key, dir: this.sort.key === key ? -this.sort.dir : 1 };
    this.render();
  }

  _value(row, key) {
    return key.startsWith("param:") ? row.params?.[key.slice(6)] : row[key];
  }

  render() {
    const { key, dir } = this.sort;
    const sorted = sortRuns(this.rows, key, dir);
    const cols = [...COLUMNS, ...this.keys.map((k) => ({ key: `param:${k}`, label: k.split(".").at(-1), title: k, num: true, digits: paramDigits(this.rows, k) }))];
    const head = h("tr", {}, h("th", { title: "replay this run with its log" }, "▶"), cols.map((c) =>
      h("th", { class: c.key === key ? `sorted ${dir > 0 ? "asc" : "desc"}` : "", title: c.title || `sort by ${c.label}`, dataset: { sort: c.key }, onclick: () => this.sortBy(c.key) }, c.label, c.key === key ? (dir > 0 ? " ▲" : " ▼") : "")));
    const body = sorted.slice(0, this.shown).map((row) =>
      h("tr", { class: row.status === "completed" ? "" : "bad", dataset: { index: row.index } },
        h("td", {}, h("button", { class: "small replay-run", title: `re-simulate run ${row.index} with its log and open it in the Run tab`, onclick: () => this.onReplay(row.index) }, "▶")),
        cols.map((c) => {
          const v = this._value(row, c.key);
          return h("td", { class: c.num ? "num" : "" }, typeof v === "number" && c.digits !== undefined ? fmt(v, c.digits) : v ?? "—");
        }),
      ));
    const more = sorted.length > this.shown
      ? h("button", { class: "small", onclick: () => { this.shown += PAGE * 5; this.render(); } }, `show more (${sorted.length - this.shown} hidden)`)
      : null;
    setChildren(this.container, h("div", { class: "table-wrap" }, h("table", { class: "list runs-table", id: "campaign-runs" }, h("thead", {}, head), h("tbody", {}, body))), more);
  }
}
