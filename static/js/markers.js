// Map furniture that tells a planner where things are: the start (home) marker at the mission
// origin, where the robot starts, and the numbers of the waypoints, as the table numbers them.

const L = window.L;
const NUMBER_MIN_GAP_PX = 16; // closer labels of one route are skipped rather than overlapped
const NUMBER_MAX_ZOOM_OUT = 13; // below this zoom a route is a line; numbers would be noise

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
    if (canvas.width !== size.x * ratio || canvas.height !== size.y * ratio) {
      canvas.width = size.x * ratio;
      canvas.height = size.y * ratio;
      canvas.style.width = `${size.x}px`;
      canvas.style.height = `${size.y}px`;
    }
    L.DomUtil.setPosition(canvas, map.containerPointToLayerPoint([0, 0]));
    const ctx = canvas.getContext("2d");
    ctx.setTransform(ratio, 0, 0, ratio, 0, 0);
    ctx.clearRect(0, 0, size.x, size.y);
    this._drawn = [];
    if (map.getZoom() < NUMBER_MAX_ZOOM_OUT) return;
    ctx.font = "bold 11px system-ui, sans-serif";
    ctx.textBaseline = "middle";
    ctx.lineWidth = 3;
    ctx.strokeStyle = "rgba(255,255,255,0.95)";
    const bounds = map.getBounds().pad(0.05);
    this.routes.views.forEach((view, r) => {
      const latlngs = view.line.latlngs;
      ctx.fillStyle = view.r === this.routes.active ? "#111" : "#555";
      let last = null;
      for (let i = 0; i < latlngs.length; i++) {
        if (!bounds.contains(latlngs[i])) continue;
        const p = map.latLngToContainerPoint(latlngs[i]);
        if (last && Math.abs(p.x - last.x) + Math.abs(p.y - last.y) < NUMBER_MIN_GAP_PX && i !== latlngs.length - 1) continue;
        last = p;
        const text = String(i + 1);
        ctx.strokeText(text, p.x + 8, p.y - 8);
        ctx.fillText(text, p.x + 8, p.y - 8);
        this._drawn.push([r, i + 1]);
      }
    });
  }
}
