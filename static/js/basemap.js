// Offline imagery: a chooser of the imagery packs the app serves (MBTiles, PMTiles), drawn as
// the map's base layer from the app's own /tiles URLs, with the pack's attribution. The
// metric grid stays as the fallback ("Grid only"), and a pack can be uploaded from here.

import { h, setChildren, toast } from "./dom.js";

const L = window.L;
const CHOICE_KEY = "weed.basemap";
const GRID_ONLY = "";

async function errorText(response) {
  try {
    const body = await response.json();
    return body?.detail?.message ?? `HTTP ${response.status}`;
  } catch {
    return `HTTP ${response.status}`;
  }
}

export class Basemap {
  constructor(map) {
    this.map = map;
    this.packs = [];
    this.current = GRID_ONLY;
    this.layer = null;
    this.onChange = null; // called after the base layer changed (the legend's Imagery switch)
    const Control = L.Control.extend({
      onAdd: () => {
        const div = L.DomUtil.create("div", "basemap leaflet-bar");
        L.DomEvent.disableClickPropagation(div);
        L.DomEvent.disableScrollPropagation(div);
        return div;
      },
    });
    // Bottom right, above the legend: the top edge belongs to the drawing toolbar.
    this.control = new Control({ position: "bottomright" }).addTo(map);
    if (!map.getPane("imageryPane")) {
      // Under the metric grid (150), so the grid and its labels stay readable on imagery.
      map.createPane("imageryPane").style.zIndex = 140;
    }
    this.el = this.control.getContainer();
    this.select = h("select", {
      id: "basemap-select",
      title: "Base layer: an offline imagery pack, or the metric grid alone",
      "aria-label": "Base layer",
      onchange: () => this.choose(this.select.value),
    });
    this.fileInput = h("input", {
      type: "file",
      accept: ".mbtiles,.pmtiles",
      id: "basemap-upload",
      hidden: true,
      onchange: () => this._upload(this.fileInput.files?.[0]),
    });
    this.zoomBtn = h(
      "button",
      { class: "icon", id: "basemap-zoom", title: "Zoom to the pack's area", onclick: () => this.zoomToPack() },
      "⤢",
    );
    const addBtn = h(
      "button",
      { class: "icon", id: "basemap-add", title: "Add an imagery pack (MBTiles or PMTiles)", onclick: () => this.fileInput.click() },
      "+",
    );
    this.el.append(h("span", { class: "basemap-label" }, "Imagery"), this.select, this.zoomBtn, addBtn, this.fileInput);
    this._renderOptions();
  }

  /** Fetch the pack list and restore the last choice (or the first pack given at start). */
  async load() {
    const response = await fetch("/api/tiles");
    if (!response.ok) throw new Error(await errorText(response));
    this.packs = (await response.json()).packs;
    const stored = localStorage.getItem(CHOICE_KEY);
    const given = this.packs.find((p) => !p.uploaded);
    const wanted = stored !== null ? stored : (given?.name ?? GRID_ONLY);
    this._renderOptions();
    this.choose(this.packs.some((p) => p.name === wanted) ? wanted : GRID_ONLY, { remember: false });
  }

  /** Show pack ``name`` as the base layer; GRID_ONLY leaves the metric grid alone. */
  choose(name, { remember = true } = {}) {
    if (this.layer) {
      this.layer.remove();
      this.layer = null;
    }
    const pack = this.packs.find((p) => p.name === name);
    this.current = pack ? pack.name : GRID_ONLY;
    if (pack) {
      const [w, s, e, n] = pack.bounds ?? [-180, -85, 180, 85];
      this.layer = L.tileLayer(pack.url, {
        // Past the pack's deepest zoom Leaflet scales its last tiles up instead of asking for
        // tiles that do not exist; outside its bounds it asks for nothing.
        maxZoom: 24,
        minNativeZoom: pack.min_zoom,
        maxNativeZoom: pack.max_zoom,
        bounds: L.latLngBounds([s, w], [n, e]),
        attribution: pack.attribution || pack.title,
        className: `basemap-${pack.name}`,
        pane: "imageryPane",
      }).addTo(this.map);
    }
    if (remember) localStorage.setItem(CHOICE_KEY, this.current);
    this.select.value = this.current;
    this.zoomBtn.disabled = !pack?.bounds;
    this.onChange?.();
  }

  /** Fit the map to the chosen pack's bounds. */
  zoomToPack() {
    const pack = this.packs.find((p) => p.name === this.current);
    if (!pack?.bounds) return;
    const [w, s, e, n] = pack.bounds;
    this.map.fitBounds([[s, w], [n, e]], { maxZoom: pack.max_zoom });
  }

  async _upload(file) {
    if (!file) return;
    const form = new FormData();
    form.append("file", file, file.name);
    const uploading = toast(`Uploading ${file.name}…`, "info", { sticky: true });
    try {
      const response = await fetch("/api/tiles", { method: "POST", body: form });
      if (!response.ok) throw new Error(await errorText(response));
      const pack = await response.json();
      this.packs = [...this.packs.filter((p) => p.name !== pack.name), pack];
      this._renderOptions();
      this.choose(pack.name);
      toast(`Imagery pack "${pack.title}" added`, "ok");
    } catch (err) {
      toast(`Imagery pack refused: ${err.message}`, "error");
    } finally {
      uploading.close();
      this.fileInput.value = "";
    }
  }

  _renderOptions() {
    const options = [h("option", { value: GRID_ONLY }, "Grid only")];
    for (const p of this.packs) {
      const zooms = `z${p.min_zoom}-${p.max_zoom}`;
      options.push(h("option", { value: p.name, title: p.attribution }, `${p.title} (${p.format}, ${zooms})`));
    }
    setChildren(this.select, options);
    this.select.value = this.current;
  }
}
