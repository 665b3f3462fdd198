// Place search without internet: coordinates typed as decimal degrees, DMS, UTM or MGRS are
// read by the app (GET /api/places, pyproj on the server), then centre the map there or move
// the mission's origin there. Place names would need a gazetteer online, so they are refused
// with a message saying which notations work.

import { h } from "./dom.js";

const L = window.L;
const EXAMPLES = "51.18, -2.03 · 51°10'48\"N 2°01'48\"W · 30U 585000 5670000 · 30UWB8500070000";

export class PlaceSearch {
  /** ``onOrigin(lat, lon)`` sets the mission origin; the map is centred by this control. */
  constructor(map, { onOrigin }) {
    this.map = map;
    this.onOrigin = onOrigin;
    this.marker = null;
    const Control = L.Control.extend({
      onAdd: () => {
        const div = L.DomUtil.create("div", "placesearch leaflet-bar");
        L.DomEvent.disableClickPropagation(div);
        L.DomEvent.disableScrollPropagation(div);
        return div;
      },
    });
    this.control = new Control({ position: "topleft" }).addTo(map);
    const el = this.control.getContainer();
    this.input = h("input", {
      id: "place-input",
      type: "text",
      placeholder: "Go to coordinates…",
      title: `Coordinates in decimal degrees, DMS, UTM or MGRS, e.g. ${EXAMPLES}`,
      "aria-label": "Go to coordinates",
      spellcheck: "false",
      onkeydown: (e) => {
        // Keys typed here are text, not the editor's shortcuts.
        e.stopPropagation();
        if (e.key === "Enter") this.go({ origin: e.shiftKey });
        if (e.key === "Escape") this.input.blur();
      },
    });
    this.message = h("div", { id: "place-message", class: "place-message", role: "alert", hidden: true });
    el.append(
      h(
        "div",
        { class: "place-row" },
        this.input,
        h("button", { id: "place-go", title: "Centre the map there (Enter)", onclick: () => this.go() }, "Go"),
        h(
          "button",
          { id: "place-origin", title: "Move the mission origin there and centre the map (Shift+Enter)", onclick: () => this.go({ origin: true }) },
          "Set origin",
        ),
      ),
      this.message,
    );
  }

  /** Keep this box below ``other`` (the drawing toolbar, which wraps to two rows on a narrow
   *  window and then covered it), moving it down by the overlap whenever ``other`` resizes. */
  keepBelow(other) {
    const box = this.control.getContainer();
    const fit = () => {
      box.style.marginTop = "";
      const overlap = other.getBoundingClientRect().bottom + 6 - box.getBoundingClientRect().top;
      if (overlap > 0) box.style.marginTop = `${10 + overlap}px`; // Leaflet's 10 px and the overlap
    };
    new ResizeObserver(fit).observe(other);
    fit();
  }

  /** Read the typed text; centre the map there, and move the origin too when ``origin``. */
  async go({ origin = false } = {}) {
    const text = this.input.value.trim();
    if (!text) return this._say(`Type coordinates, e.g. ${EXAMPLES}`, true);
    let place;
    try {
      const response = await fetch(`/api/places?q=${encodeURIComponent(text)}`);
      const body = await response.json();
      if (!response.ok) return this._say(body?.detail?.message ?? `HTTP ${response.status}`, true);
      place = body;
    } catch (err) {
      return this._say(`The app did not answer: ${err.message}`, true);
    }
    if (origin) this.onOrigin(place.lat, place.lon);
    this.map.setView([place.lat, place.lon], Math.max(this.map.getZoom(), 17));
    if (this.marker) this.marker.remove();
    this.marker = L.circleMarker([place.lat, place.lon], { radius: 7, weight: 2, color: "#1f6feb", fill: false, interactive: false, className: "place-found" }).addTo(this.map);
    const where = `${place.lat.toFixed(6)}, ${place.lon.toFixed(6)}`;
    this._say(`${place.kind.toUpperCase()} → ${where}${origin ? " (origin moved here)" : ""}`, false);
    return place;
  }

  _say(text, isError) {
    this.message.textContent = text;
    this.message.hidden = false;
    this.message.classList.toggle("error", isError);
  }
}
