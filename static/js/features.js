// Map layers for everything that is not a route: obstacles, no-go areas and the geofence (what
// the planner knows), and the world (what only the simulator sees), each group on its own
// layer so the world can be hidden. Groups are few items, so a changed group is redrawn whole.

import { escapeHtml } from "./dom.js";
import { getGroup } from "./edits.js";

const L = window.L;

export const STYLES = {
  obstacles: { color: "#5d4037", weight: 2, fillColor: "#8d6e63", fillOpacity: 0.45 },
  nogo: { color: "#c62828", weight: 2, fillColor: "#e53935", fillOpacity: 0.16, dashArray: "6 4" },
  geofence: { color: "#2e7d32", weight: 2.5, fill: false, dashArray: "12 5" },
  interest_areas: { color: "#ef6c00", weight: 2, fillColor: "#ffa726", fillOpacity: 0.18 },
  survey: { color: "#0277bd", weight: 2.5, fill: false, dashArray: "4 6" },
  "world.obstacles": { color: "#7b1fa2", weight: 2, fillColor: "#ba68c8", fillOpacity: 0.25, dashArray: "3 4" },
  "world.hazards": { color: "#ad1457", weight: 2, fillColor: "#f06292", fillOpacity: 0.22, dashArray: "2 5" },
};

const PLAN_GROUPS = ["obstacles", "nogo", "interest_areas"];
const WORLD_GROUPS = ["world.obstacles", "world.hazards"];

function latLngsOf(points) {
  return points.map((p) => [p.lat, p.lon]);
}

export function pointsOf(latlngs) {
  return latlngs.map((ll) => ({ lat: ll.lat, lon: ll.lng }));
}

export class FeatureLayers {
  /** handlers: onItemClick(group, id, layer, event), onShapeEdit(group, id, points), onTargetMove(id, lat, lon) */
  constructor(map, handlers) {
    this.map = map;
    this.handlers = handlers;
    this.plan = L.featureGroup().addTo(map);
    this.world = L.featureGroup().addTo(map);
    this.byKey = new Map(); // "group/id" -> layer
    this.snapshot = {};
    this.editing = null; // {group, id}
    map.on("zoomend", () => this._resizeLines());
  }

  update(mission) {
    for (const group of [...PLAN_GROUPS, ...WORLD_GROUPS, "world.targets"]) {
      const items = getGroup(mission, group);
      if (this.snapshot[group] !== items) this._renderGroup(group, items);
    }
    if (this.snapshot.geofence !== mission.geofence) this._renderGeofence(mission.geofence);
    const area = mission.survey?.area ?? null;
    if (this.snapshot.survey !== area) this._renderSurvey(area);
    if (this.editing) this._enableEdit(this.editing.group, this.editing.id);
  }

  setWorldVisible(visible) {
    if (visible) this.world.addTo(this.map);
    else this.world.remove();
  }

  layerFor(group, id) {
    return this.byKey.get(`${group}/${id}`);
  }

  /** Start vertex editing of an item with Geoman; ends with stopEdit or another startEdit. */
  startEdit(group, id) {
    this.stopEdit();
    this.editing = { group, id };
    this._enableEdit(group, id);
  }

  stopEdit() {
    if (!this.editing) return;
    const layer = this.layerFor(this.editing.group, this.editing.id);
    layer?.pm?.disable();
    this.editing = null;
  }

  _enableEdit(group, id) {
    const layer = this.layerFor(group, id);
    if (!layer || !layer.pm) {
      this.editing = null;
      return;
    }
    if (layer.pm.enabled()) return;
    layer.pm.enable({ allowSelfIntersection: true, snappable: false });
    layer.once("pm:edit", () => {
      const latlngs = layer.getLatLngs();
      const ring = Array.isArray(latlngs[0]) ? latlngs[0] : latlngs;
      this.handlers.onShapeEdit?.(group, id, pointsOf(ring));
    });
  }

  _container(group) {
    return group.startsWith("world.") ? this.world : this.plan;
  }

  _clear(group) {
    for (const [key, layer] of this.byKey) {
      if (key.startsWith(`${group}/`)) {
        // From its group, not from the map: while the world is hidden its layers are off the
        // map but still in the group, and layer.remove() would leave them to come back.
        this._container(group).removeLayer(layer);
        this.byKey.delete(key);
      }
    }
  }

  _renderGroup(group, items) {
    this.snapshot[group] = items;
    this._clear(group);
    for (const item of items) {
      const layer = group === "world.targets" ? this._targetLayer(item) : this._areaLayer(group, item);
      layer.on("click", (e) => {
        L.DomEvent.stopPropagation(e);
        this.handlers.onItemClick?.(group, item.id, layer, e);
      });
      layer.bindTooltip(this._title(group, item), { sticky: true });
      layer.addTo(this._container(group));
      this.byKey.set(`${group}/${item.id}`, layer);
    }
  }

  _title(group, item) {
    const world = group.startsWith("world.") ? " (world only: the planner does not know it)" : "";
    if (group === "interest_areas") return escapeHtml(`${item.name || item.id} — interest area, value ${item.value ?? 1}`);
    const what = group === "nogo" ? "no-go area" : group === "world.targets" ? `target · ${item.kind}` : item.kind || "";
    return escapeHtml(`${item.name || item.id} — ${what}${world}`);
  }

  _areaLayer(group, item) {
    const style = STYLES[group];
    if (item.shape === "line") {
      const line = L.polyline(latLngsOf(item.points), {
        ...style,
        lineCap: "butt",
        opacity: 0.85,
      });
      line._widthM = item.width_m ?? 0.3;
      this._resizeLine(line);
      return line;
    }
    return L.polygon(latLngsOf(item.points), style);
  }

  _targetLayer(item) {
    const icon = L.divIcon({
      className: "target-icon",
      html: `<span title="${escapeHtml(item.kind)}">◎</span>`,
      iconSize: [22, 22],
    });
    const marker = L.marker([item.lat, item.lon], { icon, draggable: true, keyboard: false });
    marker.on("dragend", () => {
      const ll = marker.getLatLng();
      this.handlers.onTargetMove?.(item.id, ll.lat, ll.lng);
    });
    return marker;
  }

  _renderGeofence(geofence) {
    this.snapshot.geofence = geofence;
    this._clear("geofence");
    if (!geofence) return;
    const layer = L.polygon(latLngsOf(geofence.points), STYLES.geofence);
    layer.on("click", (e) => {
      L.DomEvent.stopPropagation(e);
      this.handlers.onItemClick?.("geofence", "geofence", layer, e);
    });
    layer.bindTooltip("Geofence: the robot must stay inside", { sticky: true });
    layer.addTo(this.plan);
    this.byKey.set("geofence/geofence", layer);
  }

  _renderSurvey(area) {
    this.snapshot.survey = area;
    this._clear("survey");
    if (!area) return;
    const layer = L.polygon(latLngsOf(area), STYLES.survey);
    layer.on("click", (e) => {
      L.DomEvent.stopPropagation(e);
      this.handlers.onItemClick?.("survey", "survey", layer, e);
    });
    layer.bindTooltip("Survey area: where the planner looks", { sticky: true });
    layer.addTo(this.plan);
    this.byKey.set("survey/survey", layer);
  }

  _resizeLines() {
    for (const layer of this.byKey.values()) if (layer._widthM) this._resizeLine(layer);
  }

  // A line obstacle is drawn as wide as it is on the ground (at least 3 px so it stays visible).
  _resizeLine(line) {
    const map = this.map;
    const center = map.getCenter();
    const p = map.latLngToContainerPoint(center);
    const metresPerPixel = map.distance(center, map.containerPointToLatLng([p.x + 100, p.y])) / 100;
    line.setStyle({ weight: Math.max(3, line._widthM / metresPerPixel) });
  }
}
