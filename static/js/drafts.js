// Unsaved edits survive a reload or a crashed tab: the mission under edit is kept in
// localStorage (debounced) until it is saved, and offered back when the page opens again.

import { debounce, h } from "./dom.js";

const KEY = "weed.draft";
const SAVE_DELAY_MS = 800;

export class Drafts {
  constructor(app) {
    this.app = app;
    this.keep = debounce(() => this._write(), SAVE_DELAY_MS);
  }

  /** Note a change: keep a draft while the mission has unsaved edits, drop it once saved. */
  changed() {
    if (this.app.history.dirty && this.app.history.canUndo) this.keep();
    else this.clear();
  }

  clear() {
    this.keep.cancel?.();
    try {
      localStorage.removeItem(KEY);
    } catch {
      /* storage unavailable (private mode): drafts are a convenience */
    }
  }

  /** The stored draft, or null. */
  read() {
    try {
      const draft = JSON.parse(localStorage.getItem(KEY) || "null");
      return draft && draft.mission ? draft : null;
    } catch {
      return null;
    }
  }

  /** Offer a stored draft in the banner; restoring puts it on top of the opened mission. */
  offer() {
    const draft = this.read();
    if (!draft) return;
    const app = this.app;
    const when = new Date(draft.saved_at).toLocaleString();
    const what = draft.mission_id ? `mission "${draft.mission.name}" (edited from revision ${draft.revision})` : `the new mission "${draft.mission.name}"`;
    app.session.showBanner(
      "conflict",
      h("strong", { class: "draft-msg" }, `Unsaved changes to ${what} from ${when} were kept.`),
      h("button", { id: "btn-draft-restore", onclick: () => this._restore(draft) }, "Restore them"),
      h("button", { class: "danger", onclick: () => { this.clear(); app.session.hideBanner(); } }, "Discard"),
    );
  }

  async _restore(draft) {
    const app = this.app;
    app.session.hideBanner();
    if (draft.mission_id && draft.mission_id !== app.ui.missionId) await app.session.open(draft.mission_id);
    const opened = draft.mission_id && app.ui.missionId === draft.mission_id;
    // The draft becomes one undo step on top of what the server has, so Ctrl+Z shows theirs.
    app.apply(() => draft.mission, "restore unsaved changes");
    if (opened && app.ui.revision !== draft.revision) {
      app.session.showBanner("conflict", h("strong", {}, `The draft was made from revision ${draft.revision}; the server now has revision ${app.ui.revision}. Saving will ask before overwriting.`));
      // Save against the revision the draft was made from, so the server answers 412.
      app.ui.revision = draft.revision;
      app.ui.etag = draft.etag;
    }
  }

  _write() {
    const app = this.app;
    if (!app.history.dirty) return;
    try {
      localStorage.setItem(KEY, JSON.stringify({ mission_id: app.ui.missionId, revision: app.ui.revision, etag: app.ui.etag, saved_at: Date.now(), mission: app.history.mission }));
    } catch {
      /* quota or private mode: nothing to do */
    }
  }
}
