// The Analysis tab: run a campaign of the saved mission (runs, seed, varied parameters), follow
// it (progress, ETA, success so far), then read its result: success rate with its interval,
// completion time against the budget, outcomes, failure locations on the map, sensitivity per
// varied key, the runs (sortable, each replayable) and a side-by-side comparison with a pinned
// campaign of this or any other mission.

import { confirmDespiteErrors } from "./checks.js";
import { fmt, fmtDuration, h, setChildren, toast } from "./dom.js";
import { CampaignRows, campaignApi, failuresOf, pct } from "./analysis_api.js";
import { outcomeBars, sensitivityChart, timeHistogram } from "./analysis_charts.js";
import { rowOutcome } from "./outcome.js";
import { compareView } from "./analysis_compare.js";
import { FailureLayer } from "./analysis_map.js";
import { RunsTable } from "./analysis_table.js";

const ACTIVE = new Set(["queued", "running"]);
const POLL_MS = 500;
const LIVE_MS = 3000;
const PIN_KEY = "weed.campaign.pinned";
const VARY_KEYS = [
  ["settings.progress.time_allowance_s", "20:90"],
  ["speed_profile", "conservative,maximum"],
  ["robot.gps.sigma_m", "0.5:3"],
  ["robot.thermal.ambient_c", "10:35"],
  ["world.unknown_obstacles", "0,1,2"],
  ["world.obstacle_jitter_m", "0.5"],
];

export class AnalysisPanel {
  constructor(container, app) {
    this.app = app;
    this.missionId = null;
    this.current = null; // the campaign shown
    this.followId = null;
    this.rows = new CampaignRows();
    this.failures = new FailureLayer(app.map, (i) => this.replay(i));
    this.runsInput = h("input", { type: "number", id: "campaign-runs-count", value: 50, min: 1, step: 1, title: "how many runs" });
    this.seedInput = h("input", { type: "number", id: "campaign-seed", value: 0, min: 0, step: 1, title: "run i uses seed + i" });
    this.varyEl = h("div", { id: "campaign-vary", class: "vary-list" });
    this.startButton = h("button", { id: "btn-campaign-start", class: "primary", onclick: () => this.start() }, "▶ Start campaign");
    this.cancelButton = h("button", { id: "btn-campaign-cancel", hidden: true, onclick: () => this.cancel() }, "■ Cancel");
    this.progress = h("progress", { id: "campaign-progress", max: 1, value: 0, hidden: true });
    this.status = h("div", { id: "campaign-status", class: "run-status", role: "status" });
    this.resultEl = h("div", { id: "campaign-result" });
    this.compareEl = h("div", { id: "campaign-compare" });
    this.listEl = h("div", { id: "campaign-list" });
    this.showFailures = h("input", { type: "checkbox", id: "campaign-show-failures", checked: true, onchange: (e) => this.failures.setVisible(e.target.checked) });
    this.table = new RunsTable(h("div"), (i) => this.replay(i));
    const keys = h("datalist", { id: "vary-keys" }, VARY_KEYS.map(([k]) => h("option", { value: k })));
    setChildren(
      container,
      h("section", {}, h("h2", {}, "New campaign"),
        h("p", { class: "hint" }, "Simulate the saved mission many times with different seeds, and optionally varied parameters, to see how likely it is to finish and what breaks it."),
        h("div", { class: "row" },
          h("label", { class: "field small" }, h("span", {}, "runs"), this.runsInput),
          h("label", { class: "field small" }, h("span", {}, "seed"), this.seedInput)),
        h("div", { class: "hint" }, "Vary: KEY = A:B (uniform), A,B,C (choice) or one value"),
        this.varyEl, keys,
        h("button", { class: "small", id: "btn-vary-add", onclick: () => this.addVary() }, "+ variation"),
        h("div", { class: "row" }, this.startButton, this.cancelButton), this.progress, this.status),
      h("section", {}, h("h2", {}, "Result"), this.resultEl, this.compareEl),
      h("section", {}, h("h2", {}, "Campaigns of this mission"), this.listEl),
    );
    app.history.subscribe((_m, _p, reason) => {
      if (reason === "reset" && app.ui.missionId !== this.missionId) this.missionChanged();
    });
  }

  addVary(key = "", spec = "") {
    const row = h("div", { class: "row vary-row" },
      h("input", { type: "text", class: "vary-key", list: "vary-keys", value: key, placeholder: "key, e.g. speed_profile", "aria-label": "varied key", oninput: (e) => { const hint = VARY_KEYS.find(([k]) => k === e.target.value); if (hint) specInput.placeholder = hint[1]; } }),
      h("span", {}, "="),
      h("input", { type: "text", class: "vary-spec", value: spec, placeholder: "A:B or A,B,C", "aria-label": "values" }),
      h("button", { class: "icon small", title: "remove this variation", onclick: () => row.remove() }, "×"));
    const specInput = row.querySelector(".vary-spec");
    this.varyEl.append(row);
    return row;
  }

  /** The varied parameters of the form as "KEY=SPEC" strings (empty rows skipped). */
  varyList() {
    return [...this.varyEl.querySelectorAll(".vary-row")]
      .map((row) => [row.querySelector(".vary-key").value.trim(), row.querySelector(".vary-spec").value.trim()])
      .filter(([k, v]) => k || v)
      .map(([k, v]) => `${k}=${v}`);
  }

  /** The tab was shown (on) or left: the failure layer is only on the map while it is shown. */
  tabShown(on) {
    this.failures.setVisible(on && this.showFailures.checked);
    if (on) this.refresh();
  }

  missionChanged({ refresh = true } = {}) {
    this.missionId = this.app.ui.missionId;
    this.current = null;
    this.followId = null;
    this.failures.clear();
    this.failures.setVisible(false);
    setChildren(this.resultEl);
    setChildren(this.compareEl);
    this.status.textContent = "";
    this.progress.hidden = true;
    this.cancelButton.hidden = true;
    if (refresh && this.app.ui.tab === "analysis") this.refresh();
  }

  async refresh() {
    const id = this.app.ui.missionId;
    const most = this.app.config?.limits?.campaign_max_runs;
    if (most) {
      this.runsInput.max = most;
      this.runsInput.title = `how many runs (at most ${most} on this server)`;
    }
    if (id !== this.missionId) this.missionChanged({ refresh: false });
    this.startButton.disabled = !id || Boolean(this.followId);
    if (!id) {
      setChildren(this.listEl, h("p", { class: "hint" }, "Save the mission to run a campaign."));
      return;
    }
    try {
      const list = await campaignApi.list(id);
      this._renderList(list);
      const active = list.find((c) => ACTIVE.has(c.status));
      if (active && !this.followId) this.follow(active.id);
      else if (!this.current && !this.followId && list.length) this.show(list[0].id);
    } catch (err) {
      setChildren(this.listEl, h("p", { class: "error" }, `Cannot list campaigns: ${err.message}`));
    }
  }

  _renderList(list) {
    const pinned = localStorage.getItem(PIN_KEY);
    setChildren(this.listEl, list.length
      ? h("table", { class: "list" }, h("tbody", {}, list.map((c) =>
          h("tr", { class: c.id === this.current?.id ? "current" : "", dataset: { campaign: c.id } },
            h("td", {}, h("a", { href: "#", onclick: (e) => { e.preventDefault(); this.show(c.id); } }, `${c.runs} runs`), c.id === pinned ? " ★" : ""),
            h("td", { class: `st st-${c.status}` }, c.status),
            h("td", {}, pct(c.summary?.success_rate ?? c.progress.success_rate)),
            h("td", { class: "hint" }, c.vary.join(" · ") || `seed ${c.seed}`),
            h("td", { class: "hint" }, new Date(c.created_at).toLocaleString())))))
      : h("p", { class: "hint" }, "No campaigns yet."));
  }

  async start() {
    const app = this.app;
    if (app.history.dirty && !(await app.session.save())) return;
    if (!app.ui.missionId) return;
    // The question Run asks: a campaign of a mission that drives into a no-go area is
    // many runs of the same mistake.
    if (!(await confirmDespiteErrors(app.checks, "Start the campaign anyway?"))) return;
    const spec = { runs: Math.round(Number(this.runsInput.value)), seed: Math.round(Number(this.seedInput.value) || 0), vary: this.varyList() };
    try {
      const made = await campaignApi.start(app.ui.missionId, spec);
      this.follow(made.id);
      this.refresh();
    } catch (err) {
      const where = err.problems?.map((p) => `${[p.item, p.field].filter(Boolean).join(".")}: ${p.message}`).join("; ");
      this.status.textContent = `Cannot start: ${where || err.message}`;
      this.status.className = "run-status error";
    }
  }

  async cancel() {
    if (!this.followId) return;
    try {
      await campaignApi.cancel(this.followId);
    } catch (err) {
      toast(`Cannot cancel: ${err.message}`, "error");
    }
  }

  /** Poll a running campaign until it ends, then show its result. */
  follow(id) {
    this.followId = id;
    this.progress.hidden = false;
    this.cancelButton.hidden = false;
    this.startButton.disabled = true;
    this.status.className = "run-status";
    this.status.textContent = "Starting…";
    const tick = async () => {
      if (this.followId !== id) return;
      let c;
      try {
        c = await campaignApi.get(id);
      } catch (err) {
        this.status.textContent = `Lost the campaign: ${err.message}`;
        this.followId = null;
        return;
      }
      const p = c.progress;
      if (ACTIVE.has(c.status)) {
        // The results so far, every few seconds: a long campaign tells its story early. Only
        // the new rows are fetched, but the charts and table are drawn from all of them, so
        // the pause still grows a little with the count (5000 runs: every 5 s).
        if (c.summary && Date.now() - (this._liveAt ?? 0) > Math.max(LIVE_MS, p.done)) {
          this._liveAt = Date.now();
          await this.show(id, { live: true, campaign: c });
        }
        // Before the first result the counters are all there is; after it, the status line
        // shows the snapshot the result was drawn from (show() sets it), never a newer count.
        if (this._drawn?.id !== id) this._liveStatus(c, p.done, p.success_rate);
        this._poll = setTimeout(tick, POLL_MS);
        return;
      }
      this.followId = null;
      this.progress.hidden = true;
      this.cancelButton.hidden = true;
      this.startButton.disabled = false;
      this.status.textContent = `Campaign ${c.status}: ${p.done} of ${p.runs} runs${c.error ? ` (${c.error})` : ""}`;
      this.status.className = c.status === "completed" ? "run-status ok" : "run-status warn";
      await this.show(id);
      this.refresh();
    };
    tick();
  }

  /** The status line and progress bar of a running campaign: `done` runs, `rate` of them. */
  _liveStatus(c, done, rate) {
    const p = c.progress;
    this.progress.value = p.runs ? done / p.runs : 0;
    const eta = p.eta_s !== null ? ` · ETA ${fmtDuration(p.eta_s)}` : "";
    this.status.textContent = `${c.status} · ${done} / ${p.runs} runs · success so far ${pct(rate)}${eta}`;
  }

  /** Show a campaign's result: summary, charts, failure layer, runs (a live one: `campaign` just polled). */
  async show(id, { live = false, campaign = null } = {}) {
    const token = (this._showToken = (this._showToken ?? 0) + 1);
    try {
      const [c, all] = await Promise.all([campaign ?? campaignApi.get(id), this.rows.load(id)]);
      if (token !== this._showToken) return; // another campaign (or a newer redraw) was asked for
      this.current = c;
      if (live && this.followId !== id) return; // it ended meanwhile: the final show wins
      // One redraw, one snapshot: the summary and the rows it was made of (rows stored since
      // wait for the next redraw), and the status line says the same count and rate.
      const runs = snapshotRows(c, all);
      this._drawn = { id, runs: runs.length };
      if (live) this._liveStatus(c, c.summary?.runs ?? runs.length, c.summary?.success_rate ?? null);
      // The failure points come from the rows the page has (the same GeoJSON as /failures).
      this._renderResult(c, runs, failuresOf(runs));
      if (!live) await this._renderCompare();
      for (const tr of this.listEl.querySelectorAll("tr[data-campaign]")) tr.classList.toggle("current", tr.dataset.campaign === id);
    } catch (err) {
      if (token !== this._showToken) return;
      setChildren(this.resultEl, h("p", { class: "error" }, `Campaign ${id}: ${err.message}`));
    }
  }

  _renderResult(c, runs, failures) {
    const s = c.summary || {};
    const done = s.runs ?? c.progress.done; // the count the summary is of
    // A varied budget has no one line to draw: the runs were each held to their own.
    const varied = Boolean(s.time_budget_varied);
    const budget = varied ? null : s.time_budget_s ?? this.app.history.mission?.settings?.time_budget_s ?? null;
    const range = s.time_budget_range_s;
    const budgetText = varied && range ? `each run's own budget, varied ${fmtDuration(range[0])} – ${fmtDuration(range[1])}` : budget !== null ? fmtDuration(budget) : "—";
    const times = runs.filter((r) => r.status === "completed").map((r) => r.sim_time_s);
    const ci = s.success_ci95;
    const keys = c.vary.map((v) => v.split("=")[0]);
    this.failures.setData(failures);
    this.failures.setVisible(this.showFailures.checked && this.app.ui.tab === "analysis");
    const tableBox = this.table.container;
    this.table.show(runs, keys);
    const pinned = localStorage.getItem(PIN_KEY) === c.id;
    setChildren(this.resultEl,
      h("div", { class: "campaign-headline" },
        h("span", { class: "big", id: "campaign-success" }, pct(s.success_rate ?? c.progress.success_rate)),
        h("span", {}, " succeeded"),
        h("span", { class: "hint", id: "campaign-ci" }, ci ? ` (95 % interval ${pct(ci[0])} – ${pct(ci[1])}, Wilson)` : ""),
        h("div", { class: "hint" }, `${done} of ${c.runs} runs · ${c.status} · engine ${c.engine || "—"}${s.runs_per_s ? ` · ${fmt(s.runs_per_s, 1)} runs/s` : ""}`)),
      h("table", { class: "kv" }, h("tbody", {},
        kv("time budget", h("span", { id: "campaign-budget" }, budgetText)),
        kv(`finished with the ${reserveText(s)} reserve left`, pct(s.within_budget_rate)),
        kv("needed a backup route", pct(s.route_switch_rate)),
        kv("time p10 / p50 / p90", s.sim_time_s ? ["p10", "p50", "p90"].map((q) => fmtDuration(s.sim_time_s[q])).join(" / ") : "—"),
        kv("targets identified", s.targets && Object.keys(s.targets).length ? Object.entries(s.targets).map(([t, r]) => `${t} ${pct(r)}`).join(", ") : "—"))),
      timeHistogram(times, budget),
      outcomeBars(s.outcomes || countOutcomes(runs), done),
      h("div", { class: "row" },
        h("label", { class: "check", title: "where the failed runs ended, clustered" }, this.showFailures, ` failures on the map (${failures.features.length}${failures.unlocated ? `, ${failures.unlocated} without a position` : ""})`),
        h("button", { class: "small", disabled: !failures.features.length, onclick: () => { const b = this.failures.bounds(); if (b) this.app.map.fitBounds(b.pad(0.3), { maxZoom: 20 }); } }, "zoom to failures")),
      Object.entries(s.sensitivity || {}).map(([key, points]) => sensitivityChart(key, points)),
      h("div", { class: "row" },
        h("a", { class: "button small", href: campaignApi.csvUrl(c.id), download: `campaign-${c.id}-runs.csv` }, "⬇ runs.csv"),
        h("button", { class: "small", id: "btn-campaign-pin", onclick: () => this.pin(c.id) }, pinned ? "★ pinned for comparison" : "☆ pin for comparison"),
        h("button", { class: "small danger", id: "btn-campaign-delete", disabled: ACTIVE.has(c.status), title: ACTIVE.has(c.status) ? "cancel the campaign first" : "delete this campaign and its runs", onclick: () => this.remove(c) }, "🗑 Delete")),
      h("h3", {}, "Runs"), tableBox,
    );
  }

  /** Delete an ended campaign and its rows, after the user confirms. */
  async remove(c) {
    if (!window.confirm(`Delete this campaign (${c.progress.done} of ${c.runs} runs, ${c.vary.join(", ") || `seed ${c.seed}`}) and its results?`)) return;
    try {
      await campaignApi.remove(c.id);
    } catch (err) {
      toast(`Cannot delete the campaign: ${err.message}`, "error");
      return;
    }
    if (localStorage.getItem(PIN_KEY) === c.id) localStorage.removeItem(PIN_KEY);
    this.rows.clear();
    this.current = null;
    this.failures.clear();
    setChildren(this.resultEl, h("p", { class: "hint" }, "Campaign deleted."));
    setChildren(this.compareEl);
    toast("Campaign deleted", "ok");
    this.refresh();
  }

  pin(id) {
    localStorage.setItem(PIN_KEY, id);
    toast("Pinned: open another campaign (of this or another mission) to compare them");
    this.refresh();
    if (this.current) this.show(this.current.id);
  }

  async _renderCompare() {
    const pinned = localStorage.getItem(PIN_KEY);
    if (!pinned || !this.current || pinned === this.current.id) return setChildren(this.compareEl);
    try {
      const other = await campaignApi.get(pinned);
      setChildren(this.compareEl, compareView(other, this.current, () => { localStorage.removeItem(PIN_KEY); setChildren(this.compareEl); }));
    } catch {
      localStorage.removeItem(PIN_KEY); // the pinned campaign is gone (its mission deleted)
      setChildren(this.compareEl);
    }
  }

  /** Re-simulate run `index` of the shown campaign with its log, then follow it in the Run tab. */
  async replay(index) {
    if (!this.current) return;
    try {
      const run = await campaignApi.replay(this.current.id, index);
      toast(`Replaying run ${index} (seed ${run.seed}) with its log`, "ok");
      this.app.showTab("run");
      this.app.run._follow(run.id);
      this.app.run.refresh();
    } catch (err) {
      toast(`Cannot replay run ${index}: ${err.message}`, "error");
    }
  }
}

/** The rows a campaign answer's summary is of (its `rows_seq`); all rows for a final summary. */
function snapshotRows(c, rows) {
  const last = c.summary?.rows_seq;
  return Number.isFinite(last) && ACTIVE.has(c.status) ? rows.filter((r) => r.seq <= last) : rows;
}

function kv(label, value) {
  return h("tr", {}, h("td", {}, label), h("td", {}, value));
}

function countOutcomes(runs) {
  const out = {};
  for (const r of runs) {
    const k = rowOutcome(r);
    out[k] = (out[k] || 0) + 1;
  }
  return out;
}

/** The budget's reserve as the summary gives it ("20 %"). */
function reserveText(s) {
  return Number.isFinite(s.budget_reserve_fraction) ? `${Math.round(100 * s.budget_reserve_fraction)} %` : "budget's";
}
