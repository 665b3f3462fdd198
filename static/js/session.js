// Loading and saving the mission under edit: ETag / If-Match so a stale save is refused (412)
// and the user chooses between the other revision and their own instead of losing either.

import { api, describeProblem } from "./api.js";
import { h, setChildren, toast } from "./dom.js";
import { forServer } from "./edits.js";

export class Session {
  constructor(app) {
    this.app = app;
    this.banner = document.getElementById("banner");
  }

  /** Adopt a server record (or a new unsaved mission when id is null). */
  adopt(record, mission = record?.mission) {
    const ui = this.app.ui;
    ui.missionId = record?.id ?? null;
    ui.revision = record?.revision ?? null;
    ui.etag = record?.etag ?? null;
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

  async _conflict(err) {
    const ui = this.app.ui;
    let theirs = null;
    try {
      theirs = await api.getMission(ui.missionId);
    } catch {
      theirs = null;
    }
    const rev = theirs?.revision ?? err?.detail?.current_revision ?? "?";
    this.showBanner(
      "conflict",
      h("strong", { class: "conflict-msg" }, `Someone else saved revision ${rev} of this mission while you were editing revision ${ui.revision}.`),
      " Reload theirs (your changes are dropped) or overwrite with yours (theirs stays in the revision history).",
      h("button", { onclick: () => theirs && this.adopt(theirs) }, `Reload revision ${rev}`),
      h("button", { class: "danger", onclick: () => this.save({ overwrite: true }) }, "Overwrite with mine"),
    );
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
