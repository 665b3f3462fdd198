// Map furniture that tells a planner where things are: the start (home) marker at the mission
// origin, where the robot starts, and the numbers of the waypoints, as the table numbers them.

const L = window.L;
const NUMBER_MIN_GAP_PX = 16; // closer labels of one route are skipped rather than overlapped
const NUMBER_MAX_ZOOM_OUT = 13; // below this zoom a route is a line; numbers would be noise
const MAX_PARTIAL_LABELS = 64; // more changed numbers than this: one full redraw is cheaper

/** A draggable start marker at the mission origin; dragging it moves the origin. */
export class StartMarker {
  constructor(map, onMove) {
    const icon = L.divIcon({ className: "start-icon", html: "<span>⌂</span><b>start</b>", iconSize: [54, 24], iconAnchor: [12, 12] });
    this.marker = L.marker([0, 0], { icon, draggable: true, keyboard: false, zIndexOffset: 500, title: "" });
    this.marker.bindTooltip("Start (home): the robot starts here, at the mission origin (drag to move it)", { direction: "top", offset: [0, -10] });
    this.marker.on("dragend", () => {
      const ll = this.marker.getLatLng();
      onMove(ll.lat, ll.lng);
    });
    this.marker.addTo(map);
  }

  setOrigin(origin) {
    if (origin) this.marker.setLatLng([origin.lat, origin.lon]);
  }
}

/**
 * The leg from home (the start marker) to the primary route's first waypoint, drawn dashed:
 * the robot drives it (the estimate and the simulator count it), so the map shows it too.
 */
export class HomeLeg {
  constructor(map, renderer) {
    this.line = L.polyline([], { renderer, interactive: false, color: "#1565c0", weight: 2, opacity: 0.8, dashArray: "2 6", className: "home-leg" }).addTo(map);
    this._key = "";
  }

  update(mission) {
    const o = mission.origin;
    const first = mission.routes[0]?.waypoints[0];
    const key = first ? `${o.lat},${o.lon},${first.lat},${first.lon}` : "";
    if (key === this._key) return;
    this._key = key;
    this.line.setLatLngs(first ? [[o.lat, o.lon], [first.lat, first.lon]] : []);
  }

  /** The drawn leg as [[lat, lon], [lat, lon]], or [] (for tests). */
  latlngs() {
    return this.line.getLatLngs().map((ll) => [ll.lat, ll.lng]);
  }
}

/**
 * Waypoint numbers (1-based) beside the markers, drawn on one canvas over the map. Only the
 * numbers in view are drawn, once per frame at most, so a thousand waypoints cost a few
 * milliseconds per pan and nothing per edit elsewhere on the map.
 */
export class WaypointNumbers {
  constructor(map, routes) {
    this.map = map;
    this.routes = routes;
    // In its own pane over the markers (under popups and tooltips), placed at the container's
    // corner on every draw, as Leaflet's own canvas renderer does.
    const pane = map.getPane("wpNumbersPane") || map.createPane("wpNumbersPane");
    pane.style.zIndex = 455;
    pane.style.pointerEvents = "none";
    this.canvas = L.DomUtil.create("canvas", "wp-numbers", pane);
    this._frame = null;
    this.repaints = { full: 0, partial: 0 }; // how the canvas was repainted (for tests, benches)
    for (const ev of ["move", "zoom", "resize", "viewreset", "zoomend", "moveend"]) map.on(ev, () => this.redraw());
  }

  /** Draw again at the next frame (after an edit or a map move). */
  redraw() {
    if (this._frame) return;
    this._frame = requestAnimationFrame(() => {
      this._frame = null;
      this._draw();
    });
  }

  /** The numbers drawn last time, as [route, number] pairs (for tests and the help). */
  drawn() {
    return this._drawn ?? [];
  }

  _draw() {
    const map = this.map;
    const size = map.getSize();
    const ratio = window.devicePixelRatio || 1;
    const canvas = this.canvas;
    const corner = map.containerPointToLayerPoint([0, 0]);
    const zoom = map.getZoom();
    // The view a drawing is valid for: any move, zoom or resize means a full redraw.
    const viewKey = `${size.x}x${size.y}@${zoom}:${corner.x},${corner.y}`;
    if (canvas.width !== size.x * ratio || canvas.height !== size.y * ratio) {
      canvas.width = size.x * ratio;
      canvas.height = size.y * ratio;
      canvas.style.width = `${size.x}px`;
      canvas.style.height = `${size.y}px`;
      this._viewKey = null;
    }
    L.DomUtil.setPosition(canvas, corner);
    const ctx = canvas.getContext("2d");
    ctx.setTransform(ratio, 0, 0, ratio, 0, 0);
    const labels = zoom < NUMBER_MAX_ZOOM_OUT ? [] : this._labels();
    this._drawn = labels.map((l) => [l.r, l.n]);
    const keyed = new Map(labels.map((l) => [l.key, l]));
    let dirty = null;
    if (viewKey === this._viewKey && this._keyed) {
      // An edit in a still view changes a few numbers: repaint only their boxes. Drawing a
      // thousand numbers' text again on every edit was most of an edit's canvas time.
      dirty = [];
      for (const [key, l] of this._keyed) if (!keyed.has(key)) dirty.push(l);
      for (const [key, l] of keyed) if (!this._keyed.has(key)) dirty.push(l);
      if (dirty.length > MAX_PARTIAL_LABELS) dirty = null;
    }
    this._viewKey = viewKey;
    this._keyed = keyed;
    if (dirty && !dirty.length) return;
    this.repaints[dirty ? "partial" : "full"]++;
    ctx.save();
    if (dirty) {
      ctx.beginPath();
      for (const l of dirty) ctx.rect(...labelBox(l));
      ctx.clip();
      for (const l of dirty) ctx.clearRect(...labelBox(l));
    } else {
      ctx.clearRect(0, 0, size.x, size.y);
    }
    ctx.font = "bold 11px system-ui, sans-serif";
    ctx.textBaseline = "middle";
    ctx.lineWidth = 3;
    ctx.strokeStyle = "rgba(255,255,255,0.95)";
    const boxes = dirty?.map(labelBox);
    for (const l of labels) {
      if (boxes && !boxes.some((b) => overlaps(b, labelBox(l)))) continue;
      ctx.fillStyle = l.active ? "#111" : "#555";
      ctx.strokeText(l.text, l.x, l.y);
      ctx.fillText(l.text, l.x, l.y);
    }
    ctx.restore();
  }

  /** The numbers to draw in this view: {r, n, text, x, y, active, key}, gaps already skipped. */
  _labels() {
    const map = this.map;
    const bounds = map.getBounds().pad(0.05);
    const out = [];
    this.routes.views.forEach((view, r) => {
      const latlngs = view.line.latlngs;
      const active = view.r === this.routes.active;
      let last = null;
      for (let i = 0; i < latlngs.length; i++) {
        if (!bounds.contains(latlngs[i])) continue;
        const p = map.latLngToContainerPoint(latlngs[i]);
        if (last && Math.abs(p.x - last.x) + Math.abs(p.y - last.y) < NUMBER_MIN_GAP_PX && i !== latlngs.length - 1) continue;
        last = p;
        const text = String(i + 1);
        const x = p.x + 8;
        const y = p.y - 8;
        out.push({ r, n: i + 1, text, x, y, active, key: `${r}:${text}:${x.toFixed(1)}:${y.toFixed(1)}:${active}` });
      }
    });
    return out;
  }
}

/** The box a number covers on the canvas (its white outline included), as [x, y, w, h]. */
function labelBox(l) {
  return [l.x - 3, l.y - 9, l.text.length * 8 + 6, 18];
}

function overlaps(a, b) {
  return a[0] < b[0] + b[2] && b[0] < a[0] + a[2] && a[1] < b[1] + b[3] && b[1] < a[1] + a[3];
}
