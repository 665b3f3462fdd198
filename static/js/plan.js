// The Plan tab: what the planner is asked (survey area, interest areas with a value, target
// class, budget, reserve: mission fields, so each change is an undoable edit saved with the
// mission), the job's own options (backups, candidates, evaluation runs), Generate (the
// saved mission is planned on the server: progress, Cancel), then the candidate scan points,
// the picked candidate's route, scans and backups on the map and the candidates' table; Accept
// saves the picked candidate as the mission's next revision, one undo step like any edit.
// Every figure shown is the server's (GET /api/plans/{id}), formatted, never recomputed.

import { describeProblem } from "./api.js";
import { fmtDuration, h, setChildren, toast } from "./dom.js";
import * as E from "./edits.js";
import { pct } from "./analysis_api.js";
import { planApi } from "./plan_api.js";
import { PlanLayer } from "./plan_map.js";

const ACTIVE = new Set(["queued", "running"]);
const POLL_MS = 400;
const TARGETS = [["ied", "IED"], ["person", "person"], ["vehicle", "vehicle"]];

function num(input) {
  const v = Number(input.value);
  return input.value === "" || !Number.isFinite(v) ? null : v;
}

export class PlanPanel {
  constructor(container, app) {
    this.app = app;
    this.layer = new PlanLayer(app.map);
    this.plan = null; // the completed plan shown
    this.picked = null; // index of the candidate picked in the table
    this.followId = null;
    const input = (id, value, attrs = {}) => h("input", { type: "number", id, value, step: 1, min: 0, ...attrs });
    this.target = h("select", { id: "plan-target", onchange: (e) => app.apply((m) => E.patchSurvey(m, { target_class: e.target.value }), "survey target class") },
      TARGETS.map(([v, label]) => h("option", { value: v }, label)));
    this.budget = input("plan-budget", "", { min: 1, title: "time budget, s (the mission's setting)", onchange: () => this._setBudget() });
    this.reserve = input("plan-reserve", "", { max: 99, title: "share of the budget the plan leaves unused, %", onchange: () => this._setReserve() });
    this.value = input("plan-interest-value", 1, { step: "any", title: "the value of the next interest area drawn" });
    this.backups = input("plan-backups", 2, { max: 8 });
    this.candidates = input("plan-candidates", 3, { min: 1, max: 12 });
    this.evaluate = input("plan-evaluate", 0, { max: 200, title: "simulated runs per candidate with random targets (0: none)" });
    this.summary = h("div", { id: "plan-inputs", class: "hint" });
    this.generateButton = h("button", { id: "btn-plan-generate", class: "primary", onclick: () => this.generate() }, "▶ Generate");
    this.cancelButton = h("button", { id: "btn-plan-cancel", hidden: true, onclick: () => this.cancel() }, "■ Cancel");
    this.progress = h("progress", { id: "plan-progress", max: 1, value: 0, hidden: true });
    this.status = h("div", { id: "plan-status", class: "run-status", role: "status" });
    this.resultEl = h("div", { id: "plan-result" });
    const field = (label, el) => h("label", { class: "field small" }, h("span", {}, label), el);
    setChildren(container,
      h("section", {}, h("h2", {}, "What to survey"),
        h("p", { class: "hint" }, "Draw the survey area (the geofence when there is none) and the interest areas, where threats are likely; an area's value is what covering all of it is worth."),
        h("div", { class: "row" },
          h("button", { id: "btn-plan-survey", onclick: () => app.tools.set("survey") }, "⬓ Survey area"),
          h("button", { id: "btn-plan-interest", onclick: () => app.tools.set("interest_areas") }, "◈ Interest area"),
          field("value", this.value)),
        this.summary,
        h("div", { class: "row" }, field("find", this.target), field("budget, s", this.budget), field("reserve, %", this.reserve))),
      h("section", {}, h("h2", {}, "Generate"),
        h("div", { class: "row" }, field("backups", this.backups), field("candidates", this.candidates), field("evaluate runs", this.evaluate)),
        h("div", { class: "row" }, this.generateButton, this.cancelButton), this.progress, this.status),
      h("section", {}, h("h2", {}, "Candidates"), this.resultEl));
    app.history.subscribe((mission, _p, reason) => {
      this._renderInputs(mission);
      if (reason === "reset" && app.ui.missionId !== this.missionId) this.missionChanged();
    });
  }

  /** The value an interest area drawn now gets. */
  interestValue() {
    const v = num(this.value);
    return v !== null && v >= 0 ? v : 1;
  }

  tabShown(on) {
    this.layer.setVisible(on && Boolean(this.plan));
  }

  missionChanged() {
    this.missionId = this.app.ui.missionId;
    this.followId = null;
    this.plan = null;
    this.layer.clear();
    this.layer.setVisible(false);
    setChildren(this.resultEl);
    this.status.textContent = "";
    this._busy(false);
  }

  _setBudget() {
    const v = num(this.budget);
    if (v !== null && v > 0) this.app.apply((m) => E.patchSettings(m, { time_budget_s: v }), "time budget");
  }

  _setReserve() {
    const v = num(this.reserve);
    if (v !== null && v >= 0 && v < 100) this.app.apply((m) => E.patchSurvey(m, { reserve_fraction: v / 100 }), "survey reserve");
  }

  _renderInputs(m) {
    if (!m) return;
    const survey = m.survey || {};
    this.target.value = survey.target_class || "ied";
    if (document.activeElement !== this.budget) this.budget.value = m.settings?.time_budget_s ?? 3600;
    if (document.activeElement !== this.reserve) this.reserve.value = Math.round(100 * (survey.reserve_fraction ?? 0.1) * 10) / 10;
    const areas = m.interest_areas || [];
    const total = areas.reduce((s, a) => s + (a.value ?? 1), 0);
    const where = survey.area ? `survey area of ${survey.area.length} corners` : m.geofence ? "no survey area: the geofence is surveyed" : "no survey area and no geofence yet";
    this.summary.textContent = `${where} · ${areas.length} interest area${areas.length === 1 ? "" : "s"} (value ${total})`;
  }

  _busy(on) {
    this.progress.hidden = !on;
    this.cancelButton.hidden = !on;
    this.generateButton.disabled = on;
  }

  _say(text, kind = "") {
    this.status.className = `run-status ${kind}`.trim();
    setChildren(this.status, text);
  }

  /** Save the mission if needed, start the plan job and follow it. */
  async generate() {
    const app = this.app;
    if ((app.history.dirty || !app.ui.missionId) && !(await app.session.save())) return;
    const options = {
      target: this.target.value,
      budget: num(this.budget),
      reserve: num(this.reserve) === null ? null : num(this.reserve) / 100,
      backups: Math.round(num(this.backups) ?? 2),
      candidates: Math.round(num(this.candidates) ?? 3),
      evaluate: Math.round(num(this.evaluate) ?? 0),
    };
    try {
      const made = await planApi.start(app.ui.missionId, options);
      this.missionId = app.ui.missionId;
      this.follow(made.id);
    } catch (err) {
      this._refused("Cannot plan", err);
    }
  }

  _refused(what, err) {
    const problems = err.problems ?? [];
    this._say([h("strong", {}, `${what}: ${err.message}`), problems.length > 1 ? h("ul", {}, problems.map((p) => h("li", {}, describeProblem(p)))) : null], "error");
  }

  async cancel() {
    if (!this.followId) return;
    try {
      await planApi.cancel(this.followId);
    } catch (err) {
      toast(`Cannot cancel: ${err.message}`, "error");
    }
  }

  /** Poll the plan until it ends; then show the candidates (or why there are none). */
  follow(id) {
    this.followId = id;
    this._busy(true);
    this._say("Starting…");
    const tick = async () => {
      if (this.followId !== id) return;
      let plan;
      try {
        plan = await planApi.get(id);
      } catch (err) {
        this.followId = null;
        this._busy(false);
        return this._refused(err.status === 422 ? "No plan" : "Lost the plan", err);
      }
      this.progress.value = plan.progress;
      this._say(`${plan.status} · ${pct(plan.progress)} · ${plan.message}`);
      if (ACTIVE.has(plan.status)) {
        setTimeout(tick, POLL_MS);
        return;
      }
      this.followId = null;
      this._busy(false);
      if (plan.status !== "completed") return this._say(`Plan ${plan.status}${plan.error ? `: ${plan.error}` : ""}`, "warn");
      this._say(`Planned in ${plan.plan_time_s.toFixed(1)} s: ${plan.candidates.length} candidates`, "ok");
      this.show(plan);
    };
    tick();
  }

  /** Show a completed plan: the table, and the pre-selected candidate on the map. */
  show(plan) {
    this.plan = plan;
    this.pick(plan.chosen);
    const b = this.layer.bounds();
    if (b) this.app.map.fitBounds(b.pad(0.1), { maxZoom: 19, animate: false });
  }

  pick(index) {
    this.picked = index;
    this.layer.show(this.plan, this.plan.candidates[index]);
    this.layer.setVisible(this.app.ui.tab === "plan");
    this._renderTable();
  }

  _renderTable() {
    const plan = this.plan;
    const evaluated = plan.candidates.some((c) => c.success_rate !== undefined && c.success_rate !== null);
    const head = ["", "plan", "estimate / budget", "coverage", "scans", "backups (overlap · detour overlap)"];
    if (evaluated) head.push("success [95 % CI]", "targets", "p90 / budget");
    const rows = plan.candidates.map((c, i) => {
      const cells = [
        h("td", {}, h("input", { type: "radio", name: "plan-pick", checked: i === this.picked, "aria-label": `pick candidate ${i + 1}` }), c.chosen ? h("span", { class: "plan-chosen", title: "pre-selected: the best by the planner's rule" }, " ★") : null),
        h("td", {}, c.label),
        h("td", { class: c.estimate_s > plan.budget_s ? "error" : "" }, `${fmtDuration(c.estimate_s)} / ${fmtDuration(plan.budget_s)}`),
        h("td", { class: "plan-coverage" }, pct(c.coverage, 1)),
        h("td", {}, String(c.scan_points)),
        // One backup a line, so the table fits the panel.
        h("td", { class: "plan-backups" }, c.backups.length ? c.backups.map((b) => h("div", {}, `${b.id} ${pct(b.overlap)} · ${pct(b.detour_overlap)}`)) : "none"),
      ];
      if (evaluated) {
        const ci = c.success_ci95;
        cells.push(
          h("td", { class: "plan-success" }, `${pct(c.success_rate)}${ci ? ` [${pct(ci[0])} – ${pct(ci[1])}]` : ""}`),
          h("td", {}, c.targets_identified_mean === null || c.targets_identified_mean === undefined ? "—" : c.targets_identified_mean.toFixed(2)),
          h("td", { class: c.sim_time_p90_s > plan.budget_s ? "error" : "" }, `${fmtDuration(c.sim_time_p90_s)} / ${fmtDuration(plan.budget_s)}`),
        );
      }
      return h("tr", { class: `plan-row${i === this.picked ? " current" : ""}`, dataset: { index: i }, onclick: () => this.pick(i) }, cells);
    });
    const accepted = plan.accepted_revision ? h("p", { class: "hint" }, `Accepted as revision ${plan.accepted_revision}.`) : null;
    setChildren(this.resultEl,
      // Evaluated plans add three columns: the table scrolls inside its box, not the panel.
      h("div", { class: "table-wrap" }, h("table", { id: "plan-table", class: "list" }, h("thead", {}, h("tr", {}, head.map((t) => h("th", {}, t)))), h("tbody", {}, rows))),
      h("p", { class: "hint" }, `★ pre-selected · coverage: value of the interest cells the scans see, of ${plan.value_total}; ${plan.candidate_points.length} candidate scan points (grey), the picked route in blue, backups dashed.`),
      h("button", { id: "btn-plan-accept", class: "primary", disabled: Boolean(plan.accepted_revision), onclick: () => this.accept() }, `Accept candidate ${this.picked + 1}`),
      accepted);
  }

  /** Save the picked candidate as the mission's next revision: one undo step. */
  async accept() {
    const app = this.app;
    const k = this.picked;
    try {
      const record = await planApi.accept(this.plan.id, k, app.ui.etag);
      const mission = E.normalise(record.mission);
      app.apply(() => mission, `accept plan candidate ${k + 1}`);
      app.ui.revision = record.revision;
      app.ui.etag = record.etag;
      app.session.baseServer = mission;
      app.history.markSaved(mission);
      app.session.channel?.postMessage({ id: app.ui.missionId, revision: record.revision });
      app.run?.missionChanged();
      this.plan = { ...this.plan, accepted_revision: record.revision };
      this.layer.setVisible(false);
      this._renderTable();
      toast(`Plan accepted as revision ${record.revision} (Ctrl+Z undoes it)`, "ok");
    } catch (err) {
      this._refused("Not accepted", err);
    }
  }
}
