// The editor application: builds the map and panels, keeps the UI state (route under edit,
// selected waypoint, tool) and re-renders the parts that depend on the mission after each edit.

import { AnalysisPanel } from "./analysis.js";
import { api } from "./api.js";
import { Basemap } from "./basemap.js";
import { BudgetChip } from "./budget.js";
import { Checks } from "./checks.js";
import { ContextMenu } from "./contextmenu.js";
import { Drafts } from "./drafts.js";
import { h, toast } from "./dom.js";
import * as E from "./edits.js";
import { mixInto } from "./editing.js";
import { FeatureLayers } from "./features.js";
import { FilesPanel } from "./files.js";
import { MetricGrid } from "./grid.js";
import { MissionHistory } from "./history.js";
import { installKeyboard } from "./keyboard.js";
import { Legend } from "./legend.js";
import { Measure } from "./measure.js";
import { PoiLayer, poiToScanStop } from "./pois.js";
import { HomeLeg, StartMarker, WaypointNumbers } from "./markers.js";
import { itemForm, renderItems, renderRoutes, renderSettings } from "./panels.js";
import { PlaceSearch } from "./placesearch.js";
import { PlanPanel } from "./plan.js";
import { RouteLayers } from "./routes.js";
import { RunPanel } from "./run.js";
import { MultiSelect } from "./selection.js";
import { Session } from "./session.js";
import { WaypointTable } from "./table.js";
import { Tools } from "./tools.js";
import { VehiclePanel } from "./vehicle.js";
import { renderWaypointForm } from "./wpform.js";

const L = window.L;
const $ = (id) => document.getElementById(id);

class App {
  constructor() {
    this.history = new MissionHistory();
    this.ui = { active: 0, selected: null, tab: "mission", missionId: null, revision: null, etag: null };
    this.perf = [];
    window.__weedPerf = this.perf;
    this.config = { tile_url: null, replay_url: null, limits: {} };

    this.map = L.map("map", { center: [0, 0], zoom: 2, maxZoom: 24, zoomSnap: 0.5, boxZoom: false });
    this.map.attributionControl.setPrefix(false);
    this._scale(); // metric, or imperial when chosen
    this.grid = new MetricGrid({ origin: { lat: 0, lon: 0 } }).addTo(this.map);

    this.routes = new RouteLayers(this.map, {
      onWaypointClick: (r, i, e) => this._waypointClick(r, i, e),
      onDragMove: (r, i, latlng, e) => this.timed("drag-move", () => {}, e),
      onDragEnd: (r, i, lat, lon) => this.timed("drag", () => this.apply((m) => E.moveWaypoint(m, r, i, lat, lon), `move waypoint ${i + 1}`)),
      onGroupDragEnd: (r, indices, dLat, dLon) => this.timed("drag", () => this.apply((m) => E.moveWaypoints(m, r, indices, dLat, dLon), `move ${indices.length} waypoints`)),
      onWaypointMenu: (r, i, e) => this._waypointMenu(r, i, e),
    });
    this.numbers = new WaypointNumbers(this.map, this.routes);
    this.homeLeg = new HomeLeg(this.map, this.routes.lineRenderer);
    this.measure = new Measure(this.map);
    this.menu = new ContextMenu(this.map, $("map-wrap"));
    this.budget = new BudgetChip($("budget-chip"));
    this.startMarker = new StartMarker(this.map, (lat, lon) => this.apply((m) => E.patchMission(m, { origin: { lat, lon } }), "move start"));
    this.features = new FeatureLayers(this.map, {
      onItemClick: (group, id, layer, e) => this._itemClick(group, id, layer, e),
      onShapeEdit: (group, id, points) =>
        this.apply((m) => (group === "geofence" ? E.setGeofence(m, points) : group === "survey" ? E.patchSurvey(m, { area: points }) : E.patchItem(m, group, id, { points })), "reshape"),
      onTargetMove: (id, lat, lon) => this.apply((m) => E.patchItem(m, "world.targets", id, { lat, lon }), "move target"),
    });
    this.pois = new PoiLayer(this.map, {
      onMakeStop: (id) => this.apply((m) => poiToScanStop(m, id, this.ui.active), "make a scan stop"),
    });
    this.tools = new Tools($("toolbar"), $("mode-hint"), {
      map: this.map,
      onAddPoint: (latlng, e) => this.timed("add", () => this.addWaypointAt(latlng), e),
      onTargetPoint: (latlng) => this.apply((m) => E.addItem(m, "world.targets", { name: "", kind: "other", lat: latlng.lat, lon: latlng.lng }), "place target"),
      onShapeDrawn: (tool, points) => this._shapeDrawn(tool, points),
      onMeasurePoint: (latlng) => this.measure.click(latlng),
      onToolChange: (id) => id !== "measure" && this.measure?.clear(),
    });
    this.map.on("contextmenu", (e) => this._mapMenu(e));
    this.map.on("click", (e) => {
      if (this.routes.justDragged || this.selection.justBoxed) return;
      if (!e.originalEvent?.shiftKey) this.selection.clear();
      const tool = this.tools.current;
      if (tool === "add" || tool === "select") {
        const leg = this.routes.legAt(e.containerPoint);
        if (leg) return this._legClick(leg.r, leg.seg, e.latlng, e);
      }
      if (!this.tools.mapClick(e) && this.ui.selected) this.select(this.ui.active, null);
    });

    this.checks = new Checks(this.map, { list: $("check-list"), estimate: $("estimate"), badge: $("checks-badge") }, (lat, lon) => this.map.setView([lat, lon], Math.max(this.map.getZoom(), 19)), this.routes.lineRenderer, (byWp) => (this.routes.warnings = byWp));
    this.legend = new Legend(this);
    this.basemap = new Basemap(this.map);
    this.basemap.onChange = () => this.legend.refresh();
    this.places = new PlaceSearch(this.map, {
      onOrigin: (lat, lon) => this.apply((m) => E.patchMission(m, { origin: { lat, lon } }), "origin"),
    });
    this.places.keepBelow($("toolbar"));
    this.table = new WaypointTable($("wp-table"), {
      onSelect: (i, e) => (e?.shiftKey ? this.selection.toggle(i) : this.select(this.ui.active, i, { pan: true })),
      legs: (route, from, to) => this._legs(route, from, to),
      onPatch: (i, patch, label) => this.apply((m) => E.patchWaypoint(m, this.ui.active, i, patch), label),
      onMove: (i, to) => {
        this.apply((m) => E.reorderWaypoint(m, this.ui.active, i, to), `reorder waypoint ${i + 1}`);
        this.select(this.ui.active, to);
      },
      onDelete: (i) => this.deleteWaypoint(this.ui.active, i),
      onError: (msg) => toast(msg, "error"),
    });
    this.selection = new MultiSelect(this);
    this.session = new Session(this);
    this.drafts = new Drafts(this);
    this.files = new FilesPanel($("files-panel"), this);
    this.run = new RunPanel($("run-panel"), this);
    this.vehicle = new VehiclePanel($("run-panel"), this);
    this.analysis = new AnalysisPanel($("analysis-panel"), this);
    this.plan = new PlanPanel($("plan-panel"), this);

    this.history.subscribe((mission, previous, reason) => {
      this.render(mission, previous, reason);
      this.drafts.changed();
    });
    this._wireChrome();
    installKeyboard(this);
  }

  async start() {
    try {
      this.config = { ...this.config, ...(await api.config()) };
    } catch {
      toast("Server config unavailable: offline grid only", "warn");
    }
    // The server's numbers, defined once (weed_core): where a new mission starts, the robot's
    // speeds for the quick estimate. The map waits at 0,0 until then.
    const origin = this.config.default_origin;
    if (origin) this.map.setView([origin.lat, origin.lon], 17);
    this.checks.robotDefaults = this.config.robot ?? null;
    this.legend.setTileUrl(this.config.tile_url);
    await this.basemap.load().catch((err) => toast(`Imagery packs unavailable: ${err.message}`, "warn"));
    const fromHash = new URLSearchParams(location.hash.slice(1)).get("mission");
    const draft = this.drafts.read();
    if (!(fromHash && (await this.session.open(fromHash, { quiet: true })))) this.newMission();
    // Opening reset the history; the draft (if any) is still stored until the user decides.
    if (draft) {
      localStorage.setItem("weed.draft", JSON.stringify(draft));
      this.drafts.offer();
    }
  }

  // --- state --------------------------------------------------------------------------------

  /** Apply a pure edit as one undo step. */
  apply(edit, label) {
    return this.history.apply(edit, label);
  }

  get route() {
    return this.history.mission.routes[this.ui.active] ?? null;
  }

  newMission() {
    const c = this.map.getCenter();
    let mission = E.newMission({ lat: c.lat, lon: c.lng });
    mission = E.addRoute(mission, "Primary");
    this.session.adopt(null, mission);
  }

  /** Show a mission freshly loaded from the server or a file. */
  load(mission, { fit = true } = {}) {
    this.ui.active = 0;
    this.ui.selected = null;
    this.history.reset(E.normalise(mission));
    if (fit) this.fit();
  }

  fit() {
    const b = this.routes.bounds();
    const m = this.history.mission;
    // No animation: a zoom animation still running when the user types a new origin would end
    // by moving the map back to where it was heading (Leaflet finishes it after any setView).
    if (b) this.map.fitBounds(b.pad(0.15), { maxZoom: 20, animate: false });
    else if (m) this.map.setView([m.origin.lat, m.origin.lon], Math.max(this.map.getZoom(), 17), { animate: false });
  }

  setActive(r) {
    if (r === this.ui.active || !this.history.mission.routes[r]) return;
    this.selection.clear();
    this.ui.active = r;
    this.ui.selected = null;
    this._renderSelection();
    renderRoutes($("route-list"), this);
  }

  select(r, i, { pan = false } = {}) {
    if (r !== this.ui.active) {
      this.selection.clear();
      this.ui.active = r;
      renderRoutes($("route-list"), this);
    }
    this.ui.selected = i === null || i === undefined ? null : { r, i };
    this._renderSelection();
    if (pan && this.ui.selected) {
      const wp = this.route.waypoints[i];
      if (!this.map.getBounds().contains([wp.lat, wp.lon])) this.map.panTo([wp.lat, wp.lon]);
    }
    if (this.ui.selected) this.table.reveal(i);
  }

  addWaypointAt(latlng) {
    let r = this.ui.active;
    if (!this.history.mission.routes[r]) {
      this.apply((m) => E.addRoute(m), "add route");
      r = this.history.mission.routes.length - 1;
      this.ui.active = r;
    }
    const route = this.history.mission.routes[r];
    // With a waypoint selected (not the last), a new point goes right after it.
    const sel = this.ui.selected;
    const at = sel && sel.r === r && sel.i < route.waypoints.length - 1 ? sel.i + 1 : route.waypoints.length;
    const wp = { lat: latlng.lat, lon: latlng.lng };
    this.apply((m) => E.insertWaypoint(m, r, at, wp), `add waypoint ${at + 1}`);
    this.select(r, at);
  }

  deleteWaypoint(r, i) {
    const n = this.history.mission.routes[r]?.waypoints.length ?? 0;
    if (i < 0 || i >= n) return;
    this.apply((m) => E.deleteWaypoint(m, r, i), `delete waypoint ${i + 1}`);
    this.select(r, n - 1 > 0 ? Math.min(i, n - 2) : null);
  }

  addRoute() {
    this.apply((m) => E.addRoute(m), "add backup route");
    this.setActive(this.history.mission.routes.length - 1);
    this.tools.set("add");
    toast("Backup route added: click the map to place its waypoints");
  }

  removeRoute(r) {
    const route = this.history.mission.routes[r];
    if (!route || this.history.mission.routes.length <= 1) return;
    this.apply((m) => E.removeRoute(m, r), `remove route ${route.name || route.id}`);
    toast(`Removed ${route.name || route.id} (Ctrl+Z brings it back)`);
  }

  moveRoute(r, to) {
    this.apply((m) => E.moveRoute(m, r, to), "reorder routes");
    this.ui.active = to;
    this.render(this.history.mission, this.history.mission, "reorder");
  }

  originToCentre() {
    const c = this.map.getCenter();
    this.apply((m) => E.patchMission(m, { origin: { lat: c.lat, lon: c.lng } }), "origin");
  }

  focusItem(group, id) {
    const layer = this.features.layerFor(group, id);
    if (!layer) return;
    if (layer.getBounds) this.map.fitBounds(layer.getBounds().pad(0.5), { maxZoom: 20 });
    else this.map.setView(layer.getLatLng(), Math.max(this.map.getZoom(), 19));
    this._itemClick(group, id, layer, null);
  }

  editShape(group, id) {
    this.features.startEdit(group, id);
    $("mode-hint").textContent = "Drag the corners to reshape · Esc ends editing";
  }

  // --- rendering ----------------------------------------------------------------------------

  render(mission, previous, reason) {
    const routes = mission.routes;
    if (this.ui.active >= routes.length) this.ui.active = Math.max(0, routes.length - 1);
    const sel = this.ui.selected;
    if (sel && (sel.r !== this.ui.active || sel.i >= (routes[sel.r]?.waypoints.length ?? 0))) this.ui.selected = null;
    if (!previous || previous.origin !== mission.origin) {
      this.grid.setOrigin(mission.origin);
      this.startMarker.setOrigin(mission.origin);
      // A typed origin (or an undo of one) far off screen: go there, or the rulers read
      // "145 km W" over an empty map. Opening a mission fits its routes instead.
      if (previous && reason !== "reset" && !this.map.getBounds().contains([mission.origin.lat, mission.origin.lon])) {
        this.map.setView([mission.origin.lat, mission.origin.lon], this.map.getZoom(), { animate: false });
      }
    }
    const before = previous?.routes[this.ui.active];
    if (this.selection.size && (!before || before.waypoints.length !== routes[this.ui.active]?.waypoints.length)) this.selection.clear();
    this.routes.update(mission, this.ui.active, this.ui.selected);
    this.numbers.redraw();
    this.homeLeg.update(mission);
    this.budget.update(mission, this.config.robot, this.checks.result?.estimate?.total_time_s);
    this.features.update(mission);
    this.pois.update(mission);
    this.table.update(this.route, this.ui.selected?.i ?? -1);
    this._renderWpHeader();
    this._scheduleForm();
    renderRoutes($("route-list"), this);
    if (!previous || previous.settings !== mission.settings || previous.origin !== mission.origin || previous.description !== mission.description || reason === "reset") {
      renderSettings($("mission-settings"), this);
    }
    renderItems($("item-list"), this);
    this.legend.update();
    this.checks.update(mission);
    const name = $("mission-name");
    if (document.activeElement !== name) name.value = mission.name || "";
    this._renderChrome();
  }

  _renderSelection() {
    this.routes.setActive(this.ui.active);
    this.numbers.redraw();
    this.routes.setSelected(this.ui.selected);
    this.table.update(this.route, this.ui.selected?.i ?? -1);
    this._renderWpHeader();
    this._scheduleForm();
    this.legend.update();
  }

  // The form of the selected waypoint is rebuilt once per frame at most.
  _scheduleForm() {
    if (this._formFrame) return;
    this._formFrame = requestAnimationFrame(() => {
      this._formFrame = null;
      renderWaypointForm($("wp-form"), this.route, this.ui.selected?.i ?? -1, (patch, label) =>
        this.apply((m) => E.patchWaypoint(m, this.ui.active, this.ui.selected.i, patch), label),
      );
    });
  }

  _renderWpHeader() {
    const m = this.history.mission;
    const container = $("wp-route");
    // Rebuilt only when what it shows changed: replacing it on every edit restyled the panel.
    const key = [this.ui.active, this.route?.waypoints.length, ...m.routes.map((r) => r.name || r.id)].join("\u0000");
    if (key === this._wpHeaderKey) return;
    this._wpHeaderKey = key;
    container.replaceChildren(
      h("label", { class: "field" }, h("span", {}, "route"),
        h("select", { onchange: (e) => this.setActive(Number(e.target.value)) },
          m.routes.map((route, r) => h("option", { value: r, selected: r === this.ui.active }, `${route.name || route.id}${r === 0 ? " (primary)" : ""}`)))),
      h("span", { class: "hint" }, `${this.route?.waypoints.length ?? 0} waypoints · click a row to select · Delete removes the selected one`),
    );
  }

  _renderChrome() {
    const hist = this.history;
    $("btn-undo").disabled = !hist.canUndo;
    $("btn-redo").disabled = !hist.canRedo;
    $("btn-undo").title = hist.canUndo ? `Undo ${hist.undoLabel} (Ctrl+Z)` : "Nothing to undo";
    $("btn-redo").title = hist.canRedo ? `Redo ${hist.redoLabel} (Ctrl+Shift+Z)` : "Nothing to redo";
    const state = $("save-state");
    const rev = this.ui.revision ? `rev ${this.ui.revision}` : "not saved yet";
    state.textContent = hist.dirty ? `${rev} · unsaved changes` : rev;
    state.classList.toggle("dirty", hist.dirty);
    document.title = `${hist.dirty ? "• " : ""}${hist.mission?.name || "untitled"} — weed`;
  }

  _wireChrome() {
    $("btn-new").onclick = () => this.session.confirmDiscard() && this.newMission();
    $("btn-save").onclick = () => this.session.save();
    $("btn-undo").onclick = () => this.history.undo();
    $("btn-redo").onclick = () => this.history.redo();
    $("btn-help").onclick = () => $("help").showModal();
    $("btn-add-route").onclick = () => this.addRoute();
    $("mission-name").onchange = (e) => this.apply((m) => E.patchMission(m, { name: e.target.value }), "rename mission");
    for (const tab of document.querySelectorAll("[data-tab]")) tab.onclick = () => this.showTab(tab.dataset.tab);
    this.showTab("mission");
    window.addEventListener("beforeunload", (e) => {
      if (this.history.dirty && this.ui.missionId) e.preventDefault();
    });
  }

  showTab(name) {
    this.ui.tab = name;
    for (const tab of document.querySelectorAll("[data-tab]")) tab.setAttribute("aria-selected", String(tab.dataset.tab === name));
    for (const body of document.querySelectorAll("[data-panel]")) body.hidden = body.dataset.panel !== name;
    this.table.setVisible(name === "waypoints");
    if (name === "checks") this.checks.showing();
    if (name === "files") this.files.refresh();
    if (name === "run") this.run.refresh();
    this.analysis?.tabShown(name === "analysis");
    this.plan?.tabShown(name === "plan");
  }

  // --- map events ---------------------------------------------------------------------------

  _waypointClick(r, i, e) {
    if (this.tools.current === "measure") {
      const wp = this.history.mission.routes[r].waypoints[i];
      return this.measure.click({ lat: wp.lat, lng: wp.lon }); // measuring snaps to waypoints
    }
    if (e?.originalEvent?.shiftKey && r === this.ui.active) {
      // Shift+click builds a selection of several waypoints (the selected one joins it).
      if (!this.selection.size && this.ui.selected && this.ui.selected.i !== i) this.selection.add([this.ui.selected.i]);
      return this.selection.toggle(i);
    }
    this.selection.clear();
    if (this.tools.current === "add" && r !== this.ui.active) {
      // Placing another route's points: a click on this route's waypoint adds one there (a
      // backup often shares a point with the primary) and the route under edit stays.
      const wp = this.history.mission.routes[r].waypoints[i];
      return this.timed("add", () => this.addWaypointAt({ lat: wp.lat, lng: wp.lon }), e);
    }
    if (r !== this.ui.active) {
      const route = this.history.mission.routes[r];
      toast(`Now editing ${route.name || route.id}${r === 0 ? " (primary)" : ""}`);
    }
    return this.select(r, i);
  }

  _legClick(r, seg, latlng, e) {
    if (this.tools.current === "add" && r === this.ui.active && seg >= 0) {
      this.timed("insert", () => {
        this.apply((m) => E.insertWaypoint(m, r, seg + 1, { lat: latlng.lat, lon: latlng.lng }), `insert waypoint ${seg + 2}`);
        this.select(r, seg + 1);
      }, e);
    } else if (this.tools.current === "add") {
      this.addWaypointAt(latlng);
    } else {
      this.setActive(r);
    }
  }

  _shapeDrawn(tool, points) {
    if (tool === "geofence") return this.apply((m) => E.setGeofence(m, points), "draw geofence");
    if (tool === "line") {
      return this.apply((m) => E.addItem(m, "obstacles", { name: "", kind: "fence", shape: "line", points, width_m: 0.3, height_m: 1.5 }), "draw line obstacle");
    }
    if (tool === "world.line") {
      return this.apply((m) => E.addItem(m, "world.obstacles", { name: "", kind: "fence", shape: "line", points, width_m: 0.3, height_m: 1.5 }), "draw unknown fence");
    }
    if (points.length < 3) return toast("An area needs at least 3 corners", "error");
    const base = { name: "", points };
    if (tool === "obstacles") return this.apply((m) => E.addItem(m, "obstacles", { ...base, kind: "other", shape: "polygon" }), "draw obstacle");
    if (tool === "nogo") return this.apply((m) => E.addItem(m, "nogo", base), "draw no-go area");
    if (tool === "survey") return this.apply((m) => E.patchSurvey(m, { area: points }), "draw survey area");
    if (tool === "interest_areas") {
      return this.apply((m) => E.addItem(m, "interest_areas", { ...base, value: this.plan.interestValue() }), "draw interest area");
    }
    if (tool === "world.hazards") return this.apply((m) => E.addItem(m, "world.hazards", { ...base, kind: "steep_bank" }), "draw hazard");
    if (tool === "world.obstacles") return this.apply((m) => E.addItem(m, "world.obstacles", { ...base, kind: "fence", shape: "polygon" }), "draw unknown obstacle");
    return undefined;
  }

  _itemClick(group, id, layer, e) {
    if (this.tools.current !== "select") return;
    const latlng = e?.latlng ?? (layer.getBounds ? layer.getBounds().getCenter() : layer.getLatLng());
    const popup = L.popup({ minWidth: 220, autoPan: true }).setLatLng(latlng);
    popup.setContent(itemForm(this, group, id, () => this.map.closePopup(popup)));
    popup.openOn(this.map);
  }

  /** Run fn and record the time from the input event to the next frame in window.__weedPerf. */
  timed(kind, fn, e) {
    const t0 = e?.originalEvent?.timeStamp ?? performance.now();
    const t1 = performance.now();
    fn();
    const syncMs = performance.now() - t1;
    requestAnimationFrame(() => this.perf.push({ kind, ms: performance.now() - t0, sync_ms: syncMs, queued_ms: t1 - t0 }));
  }
}

mixInto(App);

const app = new App();
window.weedApp = app;
app.start().then(() => document.body.classList.add("ready"));
