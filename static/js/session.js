// Loading and saving the mission under edit: ETag / If-Match so a stale save is refused (412);
// then the two edits are merged field by field, and only where both changed the same thing
// the user chooses, from a diff. An open tab hears of newer revisions (other tabs of this
// browser at once, other browsers within a poll) and offers to merge them in.

import { api, describeProblem } from "./api.js";
import { h, setChildren, toast } from "./dom.js";
import { forServer, normalise } from "./edits.js";
import { mergeMissions, preview, resolveMerge } from "./merge.js";

const POLL_MS = 15000; // how often an open tab asks whether a newer revision exists

export class Session {
  constructor(app) {
    this.app = app;
    this.banner = document.getElementById("banner");
    this.baseServer = null; // the server's copy of ui.revision: their changes are read from it
    this.channel = "BroadcastChannel" in window ? new BroadcastChannel("weed-missions") : null;
    if (this.channel) this.channel.onmessage = (e) => this._heard(e.data);
    setInterval(() => this._poll(), POLL_MS);
  }

  /** Adopt a server record (or a new unsaved mission when id is null). */
  adopt(record, mission = record?.mission) {
    const ui = this.app.ui;
    ui.missionId = record?.id ?? null;
    ui.revision = record?.revision ?? null;
    ui.etag = record?.etag ?? null;
    this.baseServer = record ? normalise(record.mission) : null;
    this.hideBanner();
    this.app.load(mission);
    const hash = ui.missionId ? `#mission=${encodeURIComponent(ui.missionId)}` : " ";
    history.replaceState(null, "", hash.trim() ? hash : location.pathname);
    this.app.run?.missionChanged();
    this.app.files?.missionChanged?.();
  }

  confirmDiscard() {
    return !this.app.history.dirty || !this.app.history.canUndo || confirm("Discard the unsaved changes of this mission?");
  }

  async open(id, { quiet = false } = {}) {
    try {
      const record = await api.getMission(id);
      this.adopt(record);
      return true;
    } catch (err) {
      if (!quiet) toast(`Cannot open mission ${id}: ${err.message}`, "error");
      return false;
    }
  }

  /** Save the mission: POST when new, else PUT with If-Match; overwrite takes the newest ETag first. */
  async save({ overwrite = false } = {}) {
    const app = this.app;
    const mission = app.history.mission;
    const body = forServer(mission);
    const ui = app.ui;
    if (!mission.routes.some((route) => route.waypoints.length)) {
      this.showBanner(
        "error",
        h("strong", {}, "Not saved: the mission has no waypoints yet."),
        " Press A and click the map to place the primary route's waypoints, then save.",
        h("button", { onclick: () => this.hideBanner() }, "Dismiss"),
      );
      return false;
    }
    try {
      let record;
      if (!ui.missionId) {
        record = await api.createMission(body);
      } else {
        let etag = ui.etag;
        if (overwrite) etag = (await api.getMission(ui.missionId)).etag;
        record = await api.saveMission(ui.missionId, body, etag);
      }
      ui.missionId = record.id ?? ui.missionId;
      ui.revision = record.revision;
      ui.etag = record.etag;
      if (record.mission) this.baseServer = normalise(record.mission);
      this.channel?.postMessage({ id: ui.missionId, revision: record.revision });
      history.replaceState(null, "", `#mission=${encodeURIComponent(ui.missionId)}`);
      this.hideBanner();
      app.history.markSaved(mission);
      toast(`Saved revision ${record.revision}`, "ok");
      app.run?.missionChanged();
      return true;
    } catch (err) {
      if (err.status === 412) {
        await this._conflict(err);
      } else {
        const problems = err.problems;
        this.showBanner(
          "error",
          h("strong", {}, `Not saved: ${err.message}`),
          problems.length ? h("ul", {}, problems.slice(0, 12).map((p) => h("li", {}, describeProblem(p)))) : null,
          h("button", { onclick: () => this.hideBanner() }, "Dismiss"),
        );
      }
      return false;
    }
  }

  /** Another tab saved: tell this one when it is the same mission and a newer revision. */
  _heard(message) {
    const ui = this.app.ui;
    if (!message || message.id !== ui.missionId || !(message.revision > (ui.revision ?? 0))) return;
    if (this.banner.hidden === false && this.banner.classList.contains("banner-conflict")) return;
    this.showBanner(
      "newer",
      h("strong", { class: "newer-msg" }, `Revision ${message.revision} of this mission was saved elsewhere; you are editing revision ${ui.revision}.`),
      this.app.history.dirty ? " Merge it into your edits now, or when you save." : " Load it to stay current.",
      h("button", { onclick: () => this.mergeNewest() }, this.app.history.dirty ? "Merge it in" : `Load revision ${message.revision}`),
      h("button", { onclick: () => this.hideBanner() }, "Later"),
    );
  }

  async _poll() {
    const id = this.app.ui.missionId;
    if (!id || document.visibilityState !== "visible") return;
    try {
      const record = await api.getMission(id);
      this._heard({ id: record.id ?? id, revision: record.revision });
    } catch {
      /* offline for a moment: the next poll tries again */
    }
  }

  /** Bring the newest revision in: merged with the unsaved edits, or simply loaded. */
  async mergeNewest() {
    const theirs = await api.getMission(this.app.ui.missionId);
    if (!this.app.history.dirty) return this.adopt(theirs);
    return this._merge(theirs, { save: false });
  }

  async _conflict(err) {
    const ui = this.app.ui;
    let theirs = null;
    try {
      theirs = await api.getMission(ui.missionId);
    } catch {
      theirs = null;
    }
    if (theirs && this.baseServer) return this._merge(theirs, { save: true });
    const rev = theirs?.revision ?? err?.detail?.current_revision ?? "?";
    this.showBanner(
      "conflict",
      h("strong", { class: "conflict-msg" }, `Someone else saved revision ${rev} of this mission while you were editing revision ${ui.revision}.`),
      " Reload theirs (your changes are dropped) or overwrite with yours (theirs stays in the revision history).",
      h("button", { onclick: () => theirs && this.adopt(theirs) }, `Reload revision ${rev}`),
      h("button", { class: "danger", onclick: () => this.save({ overwrite: true }) }, "Overwrite with mine"),
    );
  }

  /** Merge their revision with this tab's edits; save when nothing collides (and save is set). */
  async _merge(theirs, { save }) {
    const app = this.app;
    const ui = app.ui;
    const other = normalise(theirs.mission);
    const result = mergeMissions({ baseServer: this.baseServer, theirs: other, baseLocal: app.history.saved, mine: app.history.mission });
    const adopt = (merged) => {
      // Their revision becomes the base: the merge is one undoable step on top of it.
      app.apply(() => merged, `merge revision ${theirs.revision}`);
      app.history.rebase(other);
      ui.revision = theirs.revision;
      ui.etag = theirs.etag;
      this.baseServer = other;
    };
    if (!result.conflicts.length) {
      adopt(result.merged);
      this.hideBanner();
      toast(`Merged revision ${theirs.revision}${result.taken.length ? `: their ${result.taken.join(", ")}` : ""}`, "ok");
      return save ? this.save() : true;
    }
    const choices = new Map(result.conflicts.map((c) => [c.path, "mine"]));
    const rows = result.conflicts.map((c) =>
      h("tr", { class: "diff-row", dataset: { path: c.path } },
        h("td", { class: "diff-path" }, c.path),
        h("td", {}, h("label", {}, h("input", { type: "radio", name: `pick-${c.path}`, value: "theirs", onchange: () => choices.set(c.path, "theirs") }), ` theirs: ${preview(c.theirs)}`)),
        h("td", {}, h("label", {}, h("input", { type: "radio", name: `pick-${c.path}`, value: "mine", checked: true, onchange: () => choices.set(c.path, "mine") }), ` mine: ${preview(c.mine)}`)),
      ),
    );
    this.showBanner(
      "conflict",
      h("strong", { class: "conflict-msg" }, `Someone else saved revision ${theirs.revision} of this mission while you were editing revision ${ui.revision}.`),
      ` Their other changes are merged${result.taken.length ? ` (${result.taken.join(", ")})` : ""}; where you both changed the same thing, choose:`,
      h("table", { class: "diff" }, h("tbody", {}, rows)),
      h("button", { class: "primary", id: "btn-save-merged", onclick: () => { adopt(resolveMerge(result, (c) => choices.get(c.path))); this.hideBanner(); this.save(); } }, "Save merged"),
      h("button", { onclick: () => this.adopt(theirs) }, `Reload revision ${theirs.revision} (drop mine)`),
    );
    return false;
  }

  showBanner(kind, ...children) {
    this.banner.className = `banner banner-${kind}`;
    setChildren(this.banner, children);
    this.banner.hidden = false;
  }

  hideBanner() {
    this.banner.hidden = true;
    this.banner.replaceChildren();
  }
}
