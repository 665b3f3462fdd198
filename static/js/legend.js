// The map legend: one row per route (click to edit it) and the layer switches (world, warnings,
// run results, grid, online imagery).

import { h, setChildren } from "./dom.js";
import { routeColour } from "./routes.js";
import { isImperial, setImperial } from "./units.js";

const L = window.L;
const TILE_URL_KEY = "weed.tileUrl";

export class Legend {
  constructor(app) {
    this.app = app;
    this.worldVisible = true;
    this.warningsVisible = true;
    this.gridVisible = true;
    this.tiles = null;
    this.tileUrl = null;
    const Control = L.Control.extend({
      onAdd: () => {
        const div = L.DomUtil.create("div", "legend leaflet-bar");
        L.DomEvent.disableClickPropagation(div);
        L.DomEvent.disableScrollPropagation(div);
        return div;
      },
    });
    this.control = new Control({ position: "bottomright" }).addTo(app.map);
    this.el = this.control.getContainer();
    this.routesEl = h("div", { class: "legend-routes" });
    this.layersEl = h("div", { class: "legend-layers" });
    this.keyEl = h(
      "details",
      { class: "legend-key" },
      h("summary", {}, "Key"),
      h("div", { class: "key-row" }, h("span", { class: "key obstacle" }), "known obstacle"),
      h("div", { class: "key-row" }, h("span", { class: "key line" }), "line obstacle (to width)"),
      h("div", { class: "key-row" }, h("span", { class: "key nogo" }), "no-go area"),
      h("div", { class: "key-row" }, h("span", { class: "key fence" }), "geofence"),
      h("div", { class: "key-row world" }, h("span", { class: "key wobs" }), "unknown obstacle (world)"),
      h("div", { class: "key-row world" }, h("span", { class: "key hazard" }), "hazard (world)"),
      h("div", { class: "key-row world" }, h("span", { class: "key target" }, "◎"), "target (world)"),
      h("div", { class: "key-row" }, h("span", { class: "key scan" }), "scan sector"),
      h("div", { class: "key-row" }, h("span", { class: "key warn" }), "check warning (see its waypoint's tooltip)"),
      h("div", { class: "key-row" }, h("span", { class: "key error-ring" }), "check error: no-go, geofence, obstacle"),
      h("div", { class: "key-row" }, h("span", { class: "key start" }, "⌂"), "start (home): the mission origin"),
      h("div", { class: "key-row run" }, h("span", { class: "key track" }), "run: actual track"),
      h("div", { class: "key-row run" }, h("span", { class: "key estimate" }), "run: the robot's own estimate"),
      h("div", { class: "key-row run" }, h("span", { class: "key robot" }, "▲"), "run: robot at the slider's time"),
      h("div", { class: "key-row run" }, h("span", { class: "key events" }, "⚑"), "run: events (click for details; the Run tab lists them)"),
      // The live vehicle of a link (vehicle.js), told apart from a run's robot and track.
      h("div", { class: "key-row vehicle" }, h("span", { class: "key vehicle" }, "▲"), "vehicle (link): live position and heading"),
      h("div", { class: "key-row vehicle" }, h("span", { class: "key vehicle-track" }), "vehicle (link): its track since connecting"),
      h("div", { class: "key-row vehicle" }, h("span", { class: "key vehicle-ring" }), "vehicle (link): the waypoint it drives to"),
    );
    this.el.append(this.routesEl, this.keyEl, this.layersEl);
    this._renderLayers();
  }

  setTileUrl(serverUrl) {
    this.tileUrl = localStorage.getItem(TILE_URL_KEY) || serverUrl || null;
    this._renderLayers();
  }

  toggleWorld(visible = !this.worldVisible) {
    this.worldVisible = visible;
    this.app.features.setWorldVisible(visible);
    this._renderLayers();
  }

  update() {
    const m = this.app.history.mission;
    if (!m) return;
    setChildren(
      this.routesEl,
      m.routes.map((route, r) =>
        h(
          "div",
          {
            class: `legend-row${r === this.app.ui.active ? " active" : ""}`,
            title: "click to edit this route",
            onclick: () => this.app.setActive(r),
          },
          h("span", { class: `line-swatch${r ? " dashed" : ""}`, style: { borderColor: routeColour(r) } }),
          `${route.name || route.id} `,
          h("span", { class: "hint" }, r === 0 ? "primary" : `backup ${r}`),
        ),
      ),
    );
  }

  _check(label, checked, onChange, title) {
    return h("label", { class: "legend-check", title }, h("input", { type: "checkbox", checked, onchange: (e) => onChange(e.target.checked) }), ` ${label}`);
  }

  _renderLayers() {
    const app = this.app;
    const rows = [
      this._check("World (simulator only)", this.worldVisible, (v) => this.toggleWorld(v), "targets, hazards and obstacles the planner does not know (W)"),
      this._check("Warnings", this.warningsVisible, (v) => {
        this.warningsVisible = v;
        app.checks?.setVisible(v);
      }, "mission check warnings (rings; their text is in the Checks tab and the waypoint tooltip)"),
      this._check("Imperial units", isImperial(), (v) => {
        setImperial(v);
        app.unitsChanged();
      }, "show lengths in feet and miles and speeds in mph (display only: missions stay in metres)"),
      this._check("Metric grid", this.gridVisible, (v) => {
        this.gridVisible = v;
        if (v) app.grid.addTo(app.map);
        else app.grid.remove();
      }, "offline base layer: metres from the mission origin"),
      h(
        "div",
        { class: "legend-tiles" },
        this._imageryCheck(),
        h("button", { class: "icon", title: "set the online tile URL ({z}/{x}/{y})", onclick: () => this._askTileUrl() }, "⚙"),
      ),
    ];
    setChildren(this.layersEl, rows);
  }

  /** The Imagery switch: on while any imagery is drawn (an offline pack or online tiles). */
  _imageryCheck() {
    const basemap = this.app.basemap;
    const pack = basemap?.layer ? basemap.current : null;
    const packs = basemap?.packs ?? [];
    const on = Boolean(this.tiles || pack);
    const title = pack
      ? `offline pack ${pack} (the Imagery box above picks another)`
      : this.tileUrl
        ? `online tiles from ${this.tileUrl}`
        : packs.length
          ? "show the last offline imagery pack"
          : "no imagery: add a pack (+ above) or set a tile URL (⚙)";
    const label = this._check("Imagery", on, (v) => this._setImagery(v), title);
    label.querySelector("input").disabled = !on && !this.tileUrl && !packs.length;
    return label;
  }

  /** Show or hide imagery: off hides the pack and the online tiles; on brings back the last. */
  _setImagery(on) {
    const basemap = this.app.basemap;
    if (!on) {
      if (basemap?.layer) {
        this._lastPack = basemap.current;
        basemap.choose("");
      }
      this._setTiles(false);
      return;
    }
    if (this.tileUrl) return this._setTiles(true);
    const packs = basemap?.packs ?? [];
    const pack = packs.find((p) => p.name === this._lastPack) ?? packs[0];
    if (pack) basemap.choose(pack.name);
    this._renderLayers();
  }

  /** Redraw the switches (the base layer changed). */
  refresh() {
    this._renderLayers();
  }

  _askTileUrl() {
    const url = prompt("Tile URL template, e.g. https://tile.openstreetmap.org/{z}/{x}/{y}.png (empty: offline only)", this.tileUrl || "");
    if (url === null) return;
    if (url.trim()) localStorage.setItem(TILE_URL_KEY, url.trim());
    else localStorage.removeItem(TILE_URL_KEY);
    this.tileUrl = url.trim() || null;
    if (this.tiles) this._setTiles(false);
    this._renderLayers();
  }

  _setTiles(on) {
    if (this.tiles) {
      this.tiles.remove();
      this.tiles = null;
    }
    if (on && this.tileUrl) {
      this.tiles = L.tileLayer(this.tileUrl, { maxZoom: 24, maxNativeZoom: 19, attribution: "imagery: tile server" }).addTo(this.app.map);
    }
    this._renderLayers();
  }
}
