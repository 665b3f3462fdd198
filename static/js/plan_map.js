// The Plan tab's map layer: the candidate scan points the planner offered the solver, and the
// picked candidate's route as the server made it (primary, its scans, its backups), drawn over
// the mission until the candidate is accepted (then the mission's own route layers show it).

const L = window.L;

const PRIMARY = { color: "#0d47a1", weight: 4, opacity: 0.85 };
const BACKUP = { color: "#6a1b9a", weight: 3, opacity: 0.8, dashArray: "8 6" };

export class PlanLayer {
  constructor(map) {
    this.map = map;
    this.group = L.featureGroup();
    this.visible = false;
  }

  setVisible(on) {
    this.visible = on;
    if (on) this.group.addTo(this.map);
    else this.group.remove();
  }

  clear() {
    this.group.clearLayers();
  }

  /** Draw the candidate scan points and candidate `cand`'s routes (the server's mission). */
  show(plan, cand) {
    this.clear();
    for (const p of plan.candidate_points ?? []) {
      L.circleMarker([p.lat, p.lon], { radius: 3, color: "#616161", weight: 1, fillOpacity: 0.5, className: "plan-candidate-point" })
        .bindTooltip("candidate scan point")
        .addTo(this.group);
    }
    const routes = cand?.mission?.routes ?? [];
    routes.forEach((route, r) => {
      const latlngs = route.waypoints.map((w) => [w.lat, w.lon]);
      const line = L.polyline(latlngs, { ...(r === 0 ? PRIMARY : BACKUP), className: r === 0 ? "plan-primary" : "plan-backup" });
      const backup = cand.backups?.find((b) => b.id === route.id);
      const title = r === 0 ? `planned primary · ${route.waypoints.length} waypoints` : `backup ${route.id} · overlap ${Math.round(100 * (backup?.overlap ?? 0))}% of its length in the primary's corridor, ${Math.round(100 * (backup?.detour_overlap ?? 0))}% of its detour in the replaced stretch's corridor`;
      line.bindTooltip(title, { sticky: true }).addTo(this.group);
      if (r !== 0) return;
      for (const w of route.waypoints) {
        if (!w.scan) continue;
        L.circleMarker([w.lat, w.lon], { radius: 7, color: "#0d47a1", weight: 2, fillColor: "#fff176", fillOpacity: 0.9, className: "plan-scan" })
          .bindTooltip(`scan ${w.name || ""}`.trim())
          .addTo(this.group);
      }
    });
  }

  bounds() {
    const b = this.group.getBounds();
    return b.isValid() ? b : null;
  }
}
