// Route rendering for the editor. All routes share one canvas renderer; each waypoint is a
// circle marker and each route one polyline. An edit only touches the layers of the waypoints
// that changed (found by identity against the previous snapshot), so adding or dragging a point
// costs the same at 10 and at 1000 waypoints.

import { ChunkedLine } from "./chunkline.js";
import { escapeHtml } from "./dom.js";
import { bearingDeg, destination, sectorLatLngs } from "./geo.js";

const L = window.L;

export const ROUTE_COLOURS = ["#1565c0", "#ef6c00", "#2e7d32", "#8e24aa", "#00838f", "#6d4c41", "#c2185b", "#546e7a"];
const SCAN_RADIUS_M = 6; // drawn radius of a scan sector [m]; a glyph, not the camera range
const TICK_LENGTH_M = 8; // drawn length of a held-heading arrow [m]

/** Compass centre of a scan sector: its own, else the arrival heading (from the previous point). */
export function scanCenterDeg(wp, previous, scan = wp.scan) {
  if (scan.center_deg !== null && scan.center_deg !== undefined) return scan.center_deg;
  return previous ? bearingDeg(previous, wp) : 0;
}

export function routeColour(r) {
  return ROUTE_COLOURS[r % ROUTE_COLOURS.length];
}

/** Tell apart the waypoints that changed between two arrays: [start, removed, added]. */
export function diffRange(before, after) {
  let start = 0;
  const common = Math.min(before.length, after.length);
  while (start < common && before[start] === after[start]) start++;
  let tail = 0;
  while (
    tail < common - start &&
    before[before.length - 1 - tail] === after[after.length - 1 - tail]
  ) {
    tail++;
  }
  return [start, before.length - start - tail, after.length - start - tail];
}

export class RouteLayers {
  /**
   * handlers: onWaypointClick(r, i, event), onLegClick(r, segment, latlng, event),
   * onDragEnd(r, i, lat, lon), onDragMove(r, i, latlng)
   */
  constructor(map, handlers) {
    this.map = map;
    this.handlers = handlers;
    // Lines and markers live on separate canvases: moving a line then repaints one path, not
    // every marker. Only the marker canvas takes pointer events (a canvas on top would hide the
    // one below); legs are hit-tested in legAt() from map clicks instead.
    if (!map.getPane("routeLinesPane")) {
      const pane = map.createPane("routeLinesPane");
      pane.style.zIndex = 440;
      pane.style.pointerEvents = "none";
    }
    if (!map.getPane("routesPane")) map.createPane("routesPane").style.zIndex = 450;
    this.lineRenderer = L.canvas({ pane: "routeLinesPane", padding: 0.1 });
    this.renderer = L.canvas({ pane: "routesPane", padding: 0.1, tolerance: 3 });
    this.group = L.layerGroup().addTo(map);
    this.views = [];
    this.active = 0;
    this.selected = null; // {r, i}
    this.marked = new Set(); // indices in the active route of a multiple selection
    this.warnings = new Map(); // "r/i" -> check messages, shown in the waypoint's tooltip
    this._drag = null;
    this._onDragMove = this._onDragMove.bind(this);
    this._onDragEnd = this._onDragEnd.bind(this);
  }

  /** Bring the layers in line with mission; active is the route under edit. */
  update(mission, active, selected) {
    const routes = mission.routes;
    const rebuild =
      routes.length !== this.views.length || routes.some((route, r) => this.views[r].id !== route.id);
    if (rebuild) {
      for (const view of this.views) this._removeView(view);
      this.views = routes.map((route, r) => this._createView(route, r));
      for (const view of this.views) view.line.bringToBack();
    } else {
      routes.forEach((route, r) => {
        if (this.views[r].route !== route) this._patchView(this.views[r], route, r);
      });
    }
    this.setActive(active, rebuild);
    this.setSelected(selected);
  }

  setActive(active, force = false) {
    if (active === this.active && !force) return;
    const old = this.active;
    this.active = active;
    for (const r of force ? this.views.keys() : [old, active]) {
      const view = this.views[r];
      if (view) this._styleView(view, r);
    }
  }

  setSelected(selected) {
    const old = this.selected;
    this.selected = selected;
    for (const s of [old, selected]) {
      if (!s) continue;
      const marker = this.views[s.r]?.markers[s.i];
      if (marker) this._styleMarker(marker, s.r);
    }
  }

  /** Mark several waypoints of the active route (a Set of indices): they move and go together. */
  setMarked(marked) {
    const old = this.marked;
    this.marked = new Set(marked);
    const view = this.views[this.active];
    if (!view) return;
    for (const i of new Set([...old, ...this.marked])) {
      const marker = view.markers[i];
      if (marker) this._styleMarker(marker, this.active);
    }
  }

  /** Indices of the active route's waypoints inside a container-pixel box [x0, y0, x1, y1]. */
  waypointsInBox(x0, y0, x1, y1) {
    const view = this.views[this.active];
    const out = [];
    if (!view) return out;
    const [left, right] = [Math.min(x0, x1), Math.max(x0, x1)];
    const [top, bottom] = [Math.min(y0, y1), Math.max(y0, y1)];
    view.line.latlngs.forEach((ll, i) => {
      const p = this.map.latLngToContainerPoint(ll);
      if (p.x >= left && p.x <= right && p.y >= top && p.y <= bottom) out.push(i);
    });
    return out;
  }

  /** Index of the active route's waypoint within tolerance_px of a container point, or -1. */
  waypointAt(point, tolerancePx = 8) {
    const view = this.views[this.active];
    if (!view) return -1;
    let best = -1;
    let bestD = tolerancePx;
    view.line.latlngs.forEach((ll, i) => {
      const d = this.map.latLngToContainerPoint(ll).distanceTo(point);
      if (d <= bestD) {
        bestD = d;
        best = i;
      }
    });
    return best;
  }

  /**
   * The leg under a container point, within tolerance_px: {r, seg} (seg i joins waypoints i and
   * i+1), trying the active route first; null when no leg is that close.
   */
  legAt(point, tolerancePx = 6) {
    const order = [this.active, ...this.views.keys()].filter((r, k, a) => a.indexOf(r) === k);
    for (const r of order) {
      const view = this.views[r];
      if (!view) continue;
      const latlngs = view.line.latlngs;
      let best = -1;
      let bestD = tolerancePx;
      let a = latlngs.length ? this.map.latLngToContainerPoint(latlngs[0]) : null;
      for (let i = 1; i < latlngs.length; i++) {
        const b = this.map.latLngToContainerPoint(latlngs[i]);
        const d = L.LineUtil.pointToSegmentDistance(point, a, b);
        if (d <= bestD) {
          bestD = d;
          best = i - 1;
        }
        a = b;
      }
      if (best >= 0) return { r, seg: best };
    }
    return null;
  }

  /** The bounds of every waypoint, or null when there are none. */
  bounds() {
    const b = L.latLngBounds([]);
    for (const view of this.views) for (const ll of view.line.latlngs) b.extend(ll);
    return b.isValid() ? b : null;
  }

  _createView(route, r) {
    const line = new ChunkedLine(this.group, this.lineRenderer);
    const view = { id: route.id, route: { ...route, waypoints: [] }, r, line, markers: [], sectors: [], ticks: [] };
    this._patchView(view, route, r);
    return view;
  }

  _removeView(view) {
    view.line.remove();
    for (const m of view.markers) m.remove();
    for (const s of view.sectors) s?.remove();
    for (const t of view.ticks) t?.remove();
  }

  _patchView(view, route, r) {
    view.r = r;
    const before = view.route.waypoints;
    const after = route.waypoints;
    const [start, removed, added] = diffRange(before, after);
    const latlngs = view.line.latlngs;
    const reuse = Math.min(removed, added);
    for (let k = 0; k < reuse; k++) {
      const i = start + k;
      const wp = after[i];
      const ll = L.latLng(wp.lat, wp.lon);
      latlngs[i] = ll;
      view.markers[i].setLatLng(ll);
      this._setSector(view, i, wp, r, after);
      this._setTick(view, i, wp, r);
    }
    if (removed > reuse) {
      const drop = removed - reuse;
      const at = start + reuse;
      latlngs.splice(at, drop);
      for (const m of view.markers.splice(at, drop)) m.remove();
      for (const s of view.sectors.splice(at, drop)) s?.remove();
      for (const t of view.ticks.splice(at, drop)) t?.remove();
    } else if (added > reuse) {
      const at = start + reuse;
      const fresh = after.slice(at, at + added - reuse);
      latlngs.splice(at, 0, ...fresh.map((wp) => L.latLng(wp.lat, wp.lon)));
      const markers = fresh.map((wp) => this._createMarker(wp, view));
      view.markers.splice(at, 0, ...markers);
      view.sectors.splice(at, 0, ...fresh.map(() => null));
      view.ticks.splice(at, 0, ...fresh.map(() => null));
      fresh.forEach((wp, k) => {
        this._setSector(view, at + k, wp, r, after);
        this._setTick(view, at + k, wp, r);
      });
    }
    if (removed !== added) {
      for (let i = start; i < view.markers.length; i++) view.markers[i]._wpIndex = i;
    }
    view.route = route;
    for (let k = 0; k < added; k++) this._styleMarker(view.markers[start + k], r);
    view.line.refresh(start, removed === added ? start + added : latlngs.length);
    if (removed !== added || start === 0 || start + removed >= before.length - 1) {
      // The first and last markers are drawn differently; restyle the new ends.
      for (const i of [0, 1, view.markers.length - 2, view.markers.length - 1]) {
        if (view.markers[i]) this._styleMarker(view.markers[i], r);
      }
    }
  }

  _createMarker(wp, view) {
    const marker = L.circleMarker([wp.lat, wp.lon], {
      renderer: this.renderer,
      radius: 6,
      bubblingMouseEvents: false,
    });
    marker._view = view;
    marker.bindTooltip(() => this._tooltip(marker), { direction: "top", offset: [0, -6] });
    marker.on("mousedown", (e) => this._onDragStart(marker, e));
    marker.on("click", (e) => {
      if (this._justDragged) return;
      this.handlers.onWaypointClick?.(marker._view.r, marker._wpIndex, e);
    });
    marker.on("contextmenu", (e) => {
      L.DomEvent.preventDefault(e.originalEvent);
      this.handlers.onWaypointMenu?.(marker._view.r, marker._wpIndex, e);
    });
    marker.addTo(this.group);
    return marker;
  }

  _tooltip(marker) {
    const view = marker._view;
    const i = marker._wpIndex;
    const wp = view.route.waypoints[i];
    if (!wp) return "";
    const parts = [`${view.route.name || view.route.id} · #${i + 1}`];
    if (wp.name) parts.push(wp.name);
    if (wp.scan) parts.push(`scan ${wp.scan.sweep_deg}° at ${wp.scan.rate_deg_s}°/s`);
    if (wp.pause_s) parts.push(`pause ${wp.pause_s} s`);
    const warnings = this.warnings?.get(`${view.r}/${i}`) ?? [];
    return [parts.join(" — "), ...warnings.map((w) => `⚠ ${w}`)].map(escapeHtml).join("<br>");
  }

  _setSector(view, i, wp, r, waypoints = view.route.waypoints) {
    const old = view.sectors[i];
    if (!wp.scan) {
      if (old) old.remove();
      view.sectors[i] = null;
      return;
    }
    const center = scanCenterDeg(wp, waypoints[i - 1]);
    const latlngs = sectorLatLngs(wp, SCAN_RADIUS_M, wp.scan.sweep_deg, center);
    if (old) {
      old.setLatLngs(latlngs);
      return;
    }
    const colour = routeColour(r);
    view.sectors[i] = L.polygon(latlngs, {
      renderer: this.lineRenderer,
      interactive: false,
      color: colour,
      weight: 1,
      fillColor: colour,
      fillOpacity: 0.18,
    }).addTo(this.group);
  }

  // A held heading is a short arrow from the waypoint; look-at is a dashed line to its point.
  _setTick(view, i, wp, r) {
    const old = view.ticks[i];
    const mode = wp.heading?.mode;
    let latlngs = null;
    if (mode === "hold") {
      const tip = destination(wp, wp.heading.heading_deg, TICK_LENGTH_M);
      const left = destination(tip, wp.heading.heading_deg + 150, TICK_LENGTH_M / 3);
      const right = destination(tip, wp.heading.heading_deg - 150, TICK_LENGTH_M / 3);
      latlngs = [[wp.lat, wp.lon], [tip.lat, tip.lon], [left.lat, left.lon], [tip.lat, tip.lon], [right.lat, right.lon]];
    } else if (mode === "look_at") {
      latlngs = [[wp.lat, wp.lon], [wp.heading.lat, wp.heading.lon]];
    }
    if (!latlngs) {
      old?.remove();
      view.ticks[i] = null;
      return;
    }
    if (old) {
      old.setLatLngs(latlngs);
      return;
    }
    view.ticks[i] = L.polyline(latlngs, {
      renderer: this.lineRenderer,
      interactive: false,
      color: "#263238",
      weight: 2,
      dashArray: mode === "look_at" ? "3 5" : null,
    }).addTo(this.group);
  }

  _styleView(view, r) {
    const isActive = r === this.active;
    const colour = routeColour(r);
    view.line.setStyle({
      color: colour,
      weight: isActive ? 3.5 : 2.5,
      opacity: isActive ? 0.95 : 0.55,
      dashArray: r === 0 ? null : "8 6",
    });
    for (const m of view.markers) this._styleMarker(m, r);
    for (const s of view.sectors) s?.setStyle({ color: colour, fillColor: colour });
  }

  _styleMarker(marker, r) {
    const i = marker._wpIndex;
    const view = marker._view;
    const wp = view.route.waypoints[i];
    const isActive = r === this.active;
    const isSelected = this.selected && this.selected.r === r && this.selected.i === i;
    const isMarked = isActive && this.marked.has(i);
    const colour = routeColour(r);
    const isEnd = i === 0 || i === view.route.waypoints.length - 1;
    marker.setStyle({
      color: isSelected || isMarked ? "#111" : colour,
      weight: isSelected || isMarked ? 3 : 2,
      radius: isSelected ? 8 : isMarked ? 7 : isEnd ? 7 : isActive ? 5.5 : 4,
      fillColor: isMarked ? "#ffd600" : i === 0 ? "#fff" : wp?.scan ? colour : isEnd ? "#222" : "#fff",
      fillOpacity: isActive ? 1 : 0.6,
      opacity: isActive ? 1 : 0.6,
    });
  }

  _onDragStart(marker, e) {
    if (e.originalEvent.button !== 0 || e.originalEvent.shiftKey || marker._view.r !== this.active) return;
    this._drag = { marker, moved: false, start: e.containerPoint };
    const i = marker._wpIndex;
    if (this.marked.has(i) && this.marked.size > 1) {
      // Dragging one of several marked waypoints moves them all by the same offset.
      const view = marker._view;
      this._drag.group = [...this.marked].sort((a, b) => a - b);
      this._drag.origin = view.line.latlngs[i];
      this._drag.from = this._drag.group.map((k) => view.line.latlngs[k]);
    }
    this.map.dragging.disable();
    this.map.on("mousemove", this._onDragMove);
    document.addEventListener("mouseup", this._onDragEnd, { once: true });
  }

  _onDragMove(e) {
    const drag = this._drag;
    if (!drag) return;
    if (!drag.moved && e.containerPoint.distanceTo(drag.start) < 3) return;
    drag.moved = true;
    drag.latlng = e.latlng;
    const { marker } = drag;
    const view = marker._view;
    const i = marker._wpIndex;
    if (drag.group) {
      const dLat = e.latlng.lat - drag.origin.lat;
      const dLng = e.latlng.lng - drag.origin.lng;
      drag.group.forEach((k, n) => {
        const ll = L.latLng(drag.from[n].lat + dLat, drag.from[n].lng + dLng);
        view.markers[k].setLatLng(ll);
        view.line.latlngs[k] = ll;
      });
      view.line.refresh(drag.group[0], drag.group.at(-1) + 1);
      this.handlers.onDragMove?.(view.r, i, e.latlng, e);
      return;
    }
    marker.setLatLng(e.latlng);
    view.line.movePoint(i, e.latlng);
    const wp = view.route.waypoints[i];
    if (view.sectors[i] && wp.scan) {
      const p = { lat: e.latlng.lat, lon: e.latlng.lng };
      const center = scanCenterDeg(p, view.route.waypoints[i - 1], wp.scan);
      view.sectors[i].setLatLngs(sectorLatLngs(p, SCAN_RADIUS_M, wp.scan.sweep_deg, center));
    }
    if (view.ticks[i]) this._setTick(view, i, { ...wp, lat: e.latlng.lat, lon: e.latlng.lng }, view.r);
    this.handlers.onDragMove?.(view.r, i, e.latlng, e);
  }

  _onDragEnd() {
    const drag = this._drag;
    this._drag = null;
    this.map.off("mousemove", this._onDragMove);
    this.map.dragging.enable();
    if (!drag?.moved) return;
    // The click that ends a drag must not select or add anything.
    this._justDragged = true;
    setTimeout(() => (this._justDragged = false), 0);
    const view = drag.marker._view;
    if (drag.group) {
      const dLat = drag.latlng.lat - drag.origin.lat;
      const dLon = drag.latlng.lng - drag.origin.lng;
      this.handlers.onGroupDragEnd?.(view.r, drag.group, dLat, dLon);
      return;
    }
    this.handlers.onDragEnd?.(view.r, drag.marker._wpIndex, drag.latlng.lat, drag.latlng.lng);
  }

  get dragging() {
    return this._drag?.moved === true;
  }

  get justDragged() {
    return this._justDragged === true;
  }
}
