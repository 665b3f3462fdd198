// The Files tab: the missions on the server (open, delete, revisions and restore), upload of a
// mission file in any supported format, and download in any format with what it dropped.

import { api, describeProblem } from "./api.js";
import { h, setChildren, toast } from "./dom.js";

export const EXPORT_FORMATS = [
  ["json", "weed mission JSON (lossless)"],
  ["geojson", "GeoJSON"],
  ["plan", "QGroundControl .plan"],
  ["waypoints", "QGC WPL 110 .waypoints"],
  ["gpx", "GPX"],
  ["kml", "KML"],
  ["kmz", "KMZ"],
];
const IMPORT_ACCEPT = ".json,.geojson,.plan,.mission,.waypoints,.txt,.gpx,.kml,.kmz";

/** The import or export change list, one line each: where in the file, what kind, what. */
export function changeList(changes) {
  return h(
    "ul",
    { class: "change-list" },
    changes.map((c) => h("li", { dataset: { kind: c.kind } }, c.where ? h("code", {}, c.where) : null, c.where ? " " : null, h("em", {}, c.kind), `: ${c.message}`)),
  );
}

export class FilesPanel {
  constructor(container, app) {
    this.app = app;
    this.importBox = h("div", { class: "import-result", id: "import-result", role: "alert" });
    this.exportNote = h("div", { class: "export-note", id: "export-note" });
    this.listEl = h("div", { class: "mission-list", id: "mission-list" });
    this.revisionsEl = h("div", { class: "revisions", id: "revisions" });
    this.fileInput = h("input", { type: "file", accept: IMPORT_ACCEPT, id: "import-file", onchange: (e) => this.importFiles(e.target.files) });
    this.polygonSelect = h("select", { id: "import-polygons", title: "what a GeoJSON or KML polygon without a weed role becomes" }, h("option", { value: "obstacle" }, "known obstacles"), h("option", { value: "nogo" }, "no-go areas"), h("option", { value: "geofence" }, "the geofence"));
    this.pointsSelect = h("select", { id: "import-points", title: "what the points of a file without any route become" }, h("option", { value: "route" }, "a route, in file order"), h("option", { value: "poi" }, "points of interest"));
    this.targetSelect = h("select", { id: "import-into", title: "make a new mission of the file, or add what it holds to the mission open in the editor" }, h("option", { value: "new" }, "a new mission"), h("option", { value: "current" }, "the mission under edit (merged)"));
    this.formatSelect = h("select", { id: "export-format", title: "file format", onchange: () => this.previewDropped() }, EXPORT_FORMATS.map(([v, label]) => h("option", { value: v }, label)));
    const drop = h(
      "label",
      { class: "dropzone", title: "drop a mission file here or click to choose one" },
      this.fileInput,
      h("span", {}, "Upload a mission: .json, .geojson, .plan, .mission, .waypoints, .gpx, .kml, .kmz — drop it here or click"),
    );
    drop.addEventListener("dragover", (e) => {
      e.preventDefault();
      drop.classList.add("over");
    });
    drop.addEventListener("dragleave", () => drop.classList.remove("over"));
    drop.addEventListener("drop", (e) => {
      e.preventDefault();
      drop.classList.remove("over");
      this.importFiles(e.dataTransfer.files);
    });
    // Upload and download first, the list last in a box of its own height: under a list of
    // sixty missions an upload's change list appeared 4000 px down, out of sight.
    setChildren(
      container,
      h("section", {}, h("h2", {}, "Upload"), drop, h("label", { class: "row hint" }, "Polygons without a weed role become ", this.polygonSelect), h("label", { class: "row hint" }, "Points of a file without a route become ", this.pointsSelect), h("label", { class: "row hint" }, "Import into ", this.targetSelect), this.importBox),
      h("section", {}, h("h2", {}, "Download"), h("div", { class: "row" }, this.formatSelect, h("button", { id: "btn-export", onclick: () => this.exportCurrent() }, "⬇ Download")), this.exportNote),
      h("section", {}, h("h2", {}, "Missions on the server"), h("div", { class: "row" }, h("button", { onclick: () => this.refresh(), title: "reload the list" }, "↻ Refresh"), h("button", { onclick: () => app.session.confirmDiscard() && app.newMission() }, "+ New mission")), this.listEl, this.revisionsEl),
    );
  }

  /** Forget what belonged to the previous mission: its revisions and its export note. */
  missionChanged() {
    this.revisionsEl.replaceChildren();
    this.exportNote.replaceChildren();
  }

  async refresh() {
    let missions;
    try {
      missions = await api.listMissions();
    } catch (err) {
      setChildren(this.listEl, h("p", { class: "error" }, `Cannot list missions: ${err.message}`));
      return;
    }
    if (!Array.isArray(missions)) missions = missions.missions ?? missions.items ?? [];
    const current = this.app.ui.missionId;
    const head = h("thead", {}, h("tr", {}, ["Mission", "Revision", "Routes · waypoints", "Saved", ""].map((t, k) => h("th", { class: `m-col-${k}` }, t))));
    const rows = missions.map((m) =>
      h(
        "tr",
        { class: m.id === current ? "current" : "", dataset: { id: m.id } },
        h("td", { class: "m-name", title: m.name || m.id }, h("a", { href: `#mission=${encodeURIComponent(m.id)}`, onclick: (e) => { e.preventDefault(); this.open(m.id); } }, m.name || m.id)),
        h("td", { title: "revision" }, `r${m.revision}`),
        h("td", { class: "hint", title: "routes · waypoints" }, `${m.route_count ?? "?"} · ${m.waypoint_count ?? "?"}`),
        h("td", { class: "hint", title: m.updated_at ? new Date(m.updated_at).toLocaleString() : "" }, m.updated_at ? new Date(m.updated_at).toLocaleString([], { dateStyle: "short", timeStyle: "short" }) : ""),
        h("td", { class: "m-actions" }, h("div", {}, h("button", { title: "revisions", onclick: () => this.showRevisions(m.id, m.name) }, "⟲ Revisions"), h("button", { class: "danger", title: "delete this mission", onclick: () => this.remove(m) }, "✕ Delete"))),
      ),
    );
    setChildren(this.listEl, rows.length ? h("table", { class: "list missions" }, head, h("tbody", {}, rows)) : h("p", { class: "hint" }, "No missions saved yet."));
  }

  async open(id) {
    if (!this.app.session.confirmDiscard()) return;
    if (await this.app.session.open(id)) {
      toast(`Opened ${this.app.history.mission.name || id}`);
      this.refresh();
    }
  }

  async remove(m) {
    if (!confirm(`Delete mission "${m.name || m.id}" and all its revisions?`)) return;
    try {
      await api.deleteMission(m.id);
      toast(`Deleted ${m.name || m.id}`);
      if (m.id === this.app.ui.missionId) this.app.newMission();
      this.refresh();
    } catch (err) {
      toast(`Cannot delete: ${err.message}`, "error");
    }
  }

  async showRevisions(id, name) {
    let revisions;
    try {
      revisions = await api.listRevisions(id);
    } catch (err) {
      setChildren(this.revisionsEl, h("p", { class: "error" }, `Cannot list revisions: ${err.message}`));
      return;
    }
    if (!Array.isArray(revisions)) revisions = revisions.revisions ?? [];
    setChildren(
      this.revisionsEl,
      h("h3", {}, `Revisions of ${name || id}`),
      h("table", { class: "list" }, h("tbody", {}, revisions.map((r) =>
        h("tr", {}, h("td", {}, `r${r.revision}`), h("td", { class: "hint" }, r.saved_at || r.created_at || r.updated_at ? new Date(r.saved_at || r.created_at || r.updated_at).toLocaleString() : ""), h("td", { class: "hint" }, r.name ?? ""), h("td", {}, h("button", { title: "make this the newest revision", onclick: () => this.restore(id, r.revision) }, "Restore"))),
      ))),
    );
  }

  async restore(id, rev) {
    try {
      // Restoring saves a new revision, so it names the revision it replaces like a save does.
      const etag = id === this.app.ui.missionId && !this.app.history.dirty ? this.app.ui.etag : (await api.getMission(id)).etag;
      const record = await api.restoreRevision(id, rev, etag);
      const full = record.mission ? record : await api.getMission(id);
      if (id === this.app.ui.missionId || confirm("Open the restored mission?")) this.app.session.adopt(full.etag ? full : await api.getMission(id));
      toast(`Restored revision ${rev} as revision ${full.revision}`, "ok");
      this.refresh();
      this.showRevisions(id, full.mission?.name);
    } catch (err) {
      toast(`Cannot restore: ${err.message}`, "error");
    }
  }

  async importFiles(files) {
    const file = files?.[0];
    if (!file) return;
    const merge = this.targetSelect.value === "current";
    const app = this.app;
    // A merge is made on the server from the saved revision: save the editor's changes first.
    if (merge && (app.history.dirty || !app.ui.missionId) && !(await app.session.save())) {
      this.fileInput.value = "";
      return;
    }
    setChildren(this.importBox, h("p", { class: "hint" }, `Reading ${file.name}…`));
    try {
      const options = { polygons: this.polygonSelect.value, points: this.pointsSelect.value };
      if (merge) Object.assign(options, { into: app.ui.missionId, etag: app.ui.etag });
      const record = await api.importMission(file, options);
      const full = record.etag && record.mission ? record : await api.getMission(record.id);
      this.app.session.adopt(full);
      const changes = record.changes || [];
      const verb = merge ? `Merged ${file.name} into` : `Imported ${file.name} as`;
      const done = h("p", { class: "ok" }, `✓ ${verb} "${full.mission.name}" (revision ${full.revision}).`);
      setChildren(
        this.importBox,
        done,
        changes.length
          ? h("div", { class: "warn-box", id: "import-changes" }, h("strong", {}, `${file.name}: what the import changed, dropped or interpreted:`), changeList(changes))
          : h("p", { class: "ok" }, "Nothing changed or dropped."),
      );
      this.importBox.scrollIntoView({ block: "nearest" });
      toast(`Imported ${file.name}`, "ok");
      this.refresh();
    } catch (err) {
      const problems = err.problems;
      setChildren(
        this.importBox,
        h("div", { class: "error-box" },
          h("strong", {}, `Could not import ${file.name}: ${err.message}`),
          problems.length ? h("ul", {}, problems.map((p) => h("li", {}, describeProblem(p)))) : null),
      );
      toast(`Import failed: ${err.message}`, "error");
    } finally {
      this.fileInput.value = "";
    }
  }

  /** Say what the chosen format would drop, before anything is downloaded. */
  async previewDropped() {
    const id = this.app.ui.missionId;
    const format = this.formatSelect.value;
    if (!id) {
      setChildren(this.exportNote, h("p", { class: "hint" }, "Save the mission first: downloads are made from the saved revision."));
      return;
    }
    try {
      const { dropped } = await api.exportMission(id, format);
      if (this.formatSelect.value !== format) return; // the user chose again meanwhile
      this._showDropped(EXPORT_FORMATS.find(([v]) => v === format)?.[1] ?? format, dropped, "would drop");
    } catch (err) {
      setChildren(this.exportNote, h("p", { class: "error" }, `Cannot check ${format}: ${err.message}`));
    }
  }

  _showDropped(name, dropped, verb = "dropped") {
    setChildren(
      this.exportNote,
      dropped.length
        ? h("div", { class: "warn-box" }, h("strong", {}, `${name}: this format cannot hold everything. ${verb === "dropped" ? "Dropped" : "It would drop"}:`), h("ul", {}, dropped.map((d) => h("li", {}, d))))
        : h("p", { class: "ok" }, `✓ ${name}: nothing ${verb === "dropped" ? "dropped" : "would be dropped"}.`),
    );
  }

  async exportCurrent() {
    const app = this.app;
    const id = app.ui.missionId;
    if (!id) {
      setChildren(this.exportNote, h("p", { class: "error" }, "Save the mission first: downloads are made from the saved revision."));
      return;
    }
    if (app.history.dirty && !(await app.session.save())) return;
    const format = this.formatSelect.value;
    try {
      const { blob, filename, dropped } = await api.exportMission(id, format);
      const ext = format === "json" ? "weed.json" : format;
      const name = filename || `${(app.history.mission.name || "mission").replace(/[^\w.-]+/g, "_")}.${ext}`;
      const url = URL.createObjectURL(blob);
      const link = h("a", { href: url, download: name });
      document.body.append(link);
      link.click();
      link.remove();
      setTimeout(() => URL.revokeObjectURL(url), 10_000);
      this._showDropped(name, dropped);
    } catch (err) {
      setChildren(this.exportNote, h("p", { class: "error" }, `Download failed: ${err.message}`));
    }
  }
}
