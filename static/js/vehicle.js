// The vehicle link on the Run tab: connect to a MAVLink vehicle, upload the saved mission,
// download what the vehicle holds into a new mission, command it (each asked for confirmation),
// and watch it live on the map beside the plan: position, heading, track and the waypoint it
// drives to (ringed when the open mission is the one the vehicle holds).

import { api } from "./api.js";
import { fmt, h, setChildren, toast } from "./dom.js";

const L = window.L;
const TRACK_POINTS = 5000; // the live track keeps its last this many positions

/** One readable line of a link's state. */
export function linkLine(link) {
  if (!link) return "not connected";
  const t = link.telemetry || {};
  const parts = [link.status];
  if (link.vehicle) parts.push(`${(link.vehicle.autopilot || "").replace("MAV_AUTOPILOT_", "")} ${(link.vehicle.type || "").replace("MAV_TYPE_", "").toLowerCase().replace(/_/g, " ")}`);
  if (t.mode) parts.push(t.mode);
  if (t.armed !== null && t.armed !== undefined) parts.push(t.armed ? "ARMED" : "disarmed");
  if (t.gps_fix) parts.push(`GPS ${t.gps_fix}${t.satellites != null ? ` (${t.satellites} sats)` : ""}`);
  if (t.battery_v != null) parts.push(`battery ${fmt(t.battery_v, 1)} V${t.battery_pct != null ? ` ${t.battery_pct} %` : ""}`);
  if (t.link_quality != null) parts.push(`link ${Math.round(t.link_quality * 100)} %`);
  const temps = (t.driver_temps_c || []).filter((x) => x != null);
  if (temps.length) parts.push(`drivers ≤ ${Math.max(...temps)} °C`);
  // MAVLink numbers items (home, speed commands and all); the map numbers waypoints from 1.
  const to = t.waypoint_index != null ? ` (to waypoint ${t.waypoint_index + 1})` : "";
  if (t.mission_seq != null) parts.push(`item ${t.mission_seq}${t.mission_total != null ? `/${t.mission_total}` : ""}${to}`);
  return parts.join(" · ");
}

export class VehiclePanel {
  constructor(container, app) {
    this.app = app;
    this.link = null; // the last GET /api/links/{id} (or telemetry event) body
    this.id = null;
    this.source = null;
    this.layer = L.layerGroup();
    this.track = null;
    this.marker = null;
    this.ring = null; // around the waypoint the vehicle drives to
    this.heldId = null; // the mission the vehicle holds, when this page uploaded or downloaded it
    this.endpoint = h("input", { type: "text", id: "link-endpoint", placeholder: "udpout:127.0.0.1:14550", title: "MAVLink endpoint: udpin:HOST:PORT, udpout:HOST:PORT, tcp:HOST:PORT or /dev/ttyUSB0,57600" });
    this.connectButton = h("button", { id: "btn-link-connect", onclick: () => this.connect() }, "Connect");
    this.closeButton = h("button", { id: "btn-link-close", hidden: true, onclick: () => this.close() }, "Disconnect");
    this.status = h("div", { id: "link-status", class: "run-status", role: "status" }, "not connected");
    const action = (id, label, title, fn) => h("button", { id, title, disabled: true, onclick: fn }, label);
    this.actions = [
      action("btn-link-upload", "⇪ Upload mission", "send the saved mission's primary route, fences and rally points", () => this.upload()),
      action("btn-link-download", "⇩ Download", "make a new mission of what the vehicle holds", () => this.download()),
      action("btn-link-arm", "Arm", "arm the vehicle's motors", () => this.command("arm")),
      action("btn-link-disarm", "Disarm", "disarm the vehicle's motors", () => this.command("disarm")),
      action("btn-link-start", "▶ Start", "start the mission (MISSION_START)", () => this.command("start")),
      action("btn-link-pause", "❚❚ Pause", "hold where it is (mode HOLD)", () => this.command("pause")),
      action("btn-link-auto", "Resume", "continue the mission (mode AUTO)", () => this.command("mode", "AUTO")),
    ];
    this.result = h("div", { id: "link-result", class: "hint" });
    this.events = h("ol", { id: "link-events", class: "run-events" });
    container.append(
      h("section", { id: "vehicle-link" },
        h("h2", {}, "Vehicle link"),
        h("div", { class: "row" }, this.endpoint, this.connectButton, this.closeButton),
        this.status,
        h("div", { class: "row wrap" }, ...this.actions),
        this.result,
        this.events,
        h("p", { class: "hint" }, "A MAVLink mission carries the primary route only: backup routes, heading modes and names stay here. Every command asks first, and only planners may send them."),
      ),
    );
  }

  async connect() {
    const endpoint = this.endpoint.value.trim();
    if (!endpoint) return;
    try {
      // The session is recorded as a run of the open (saved) mission, to replay beside its plan.
      const link = await api.openLink(endpoint, this.app.ui.missionId || null);
      this.id = link.id;
      this._show(link);
      this._listen();
      this.connectButton.hidden = true;
      this.closeButton.hidden = false;
    } catch (err) {
      this.status.textContent = `Cannot connect: ${err.message}`;
      this.status.className = "run-status error";
    }
  }

  _listen() {
    this.source?.close();
    const source = new EventSource(api.linkEventsUrl(this.id));
    this.source = source;
    source.addEventListener("telemetry", (e) => this._show(JSON.parse(e.data)));
    source.addEventListener("event", (e) => this._event(JSON.parse(e.data)));
    source.addEventListener("end", () => source.close());
  }

  _show(link) {
    this.link = link;
    this.status.textContent = linkLine(link);
    this.status.className = `run-status link-${link.status}`;
    const ready = link.status === "connected";
    for (const b of this.actions) b.disabled = !ready;
    const t = link.telemetry || {};
    if (t.lat == null || t.lon == null) return;
    const at = [t.lat, t.lon];
    if (!this.marker) {
      const icon = L.divIcon({ className: "vehicle-icon", html: '<span class="vehicle-arrow">▲</span>', iconSize: [26, 26] });
      this.marker = L.marker(at, { icon, interactive: false, keyboard: false });
      this.track = L.polyline([], { className: "vehicle-track", color: "#6a1b9a", weight: 3 });
      this.layer.addLayer(this.track).addLayer(this.marker).addTo(this.app.map);
    }
    this.marker.setLatLng(at);
    this._current(t.waypoint_index);
    const arrow = this.marker.getElement()?.querySelector(".vehicle-arrow");
    if (arrow && t.heading_deg != null) arrow.style.transform = `rotate(${t.heading_deg}deg)`;
    const points = this.track.getLatLngs();
    const last = points[points.length - 1];
    if (!last || last.lat !== at[0] || last.lng !== at[1]) {
      points.push(L.latLng(at));
      if (points.length > TRACK_POINTS) points.splice(0, points.length - TRACK_POINTS);
      this.track.setLatLngs(points);
    }
  }

  /** Ring the waypoint the vehicle drives to, when the open mission is the one it holds. */
  _current(index) {
    const route = this.app.history.mission?.routes?.[0];
    const wp = this.heldId && this.heldId === this.app.ui.missionId && index != null ? route?.waypoints?.[index] : null;
    if (!wp) {
      if (this.ring) this.layer.removeLayer(this.ring);
      this.ring = null;
      return;
    }
    if (!this.ring) {
      this.ring = L.circleMarker([wp.lat, wp.lon], { radius: 14, className: "vehicle-current", color: "#6a1b9a", weight: 3, fill: false, interactive: false });
      this.layer.addLayer(this.ring);
    }
    this.ring.setLatLng([wp.lat, wp.lon]);
    this.ring.getElement()?.setAttribute("data-index", String(index));
  }

  _event(ev) {
    this.events.prepend(h("li", { class: `link-ev link-ev-${ev.kind}` }, ev.message));
    while (this.events.children.length > 20) this.events.lastChild.remove();
  }

  async upload() {
    const id = this.app.ui.missionId;
    if (!id) return toast("Save the mission first", "error");
    if (this.app.history.dirty) return toast("Save the mission first: the vehicle gets the saved revision", "error");
    if (!window.confirm("Upload the saved mission to the vehicle? It replaces the mission, fence and rally points the vehicle holds.")) return;
    this.result.textContent = "Uploading…";
    try {
      const done = await api.linkUpload(this.id, id);
      const lost = (done.dropped || []).map((d) => `• ${d}`).join("\n");
      this.result.textContent = `Uploaded: ${done.items} mission, ${done.fence_items} fence, ${done.rally_items} rally item(s).`;
      this.result.title = lost;
      this.heldId = id; // the vehicle now holds this mission's route
      toast("Mission uploaded to the vehicle");
    } catch (err) {
      this.result.textContent = `Upload failed: ${err.message}`;
    }
  }

  async download() {
    if (!window.confirm("Download the vehicle's mission into a new mission?")) return;
    this.result.textContent = "Downloading…";
    try {
      const got = await api.linkDownload(this.id);
      this.heldId = got.mission_id;
      setChildren(
        this.result,
        "Downloaded into ",
        h("a", { id: "link-downloaded", href: `#mission=${encodeURIComponent(got.mission_id)}`, dataset: { id: got.mission_id }, onclick: (e) => { e.preventDefault(); this.app.files?.open(got.mission_id); } }, "a new mission"),
        ` (${got.notes.length} change${got.notes.length === 1 ? "" : "s"}).`,
      );
      this.result.title = got.notes.join("\n");
    } catch (err) {
      this.result.textContent = `Download failed: ${err.message}`;
    }
  }

  async command(name, mode = null) {
    const words = { arm: "Arm the vehicle's motors", disarm: "Disarm the vehicle's motors", start: "Start the mission: the vehicle will drive", pause: "Hold the vehicle where it is", mode: `Switch the vehicle to ${mode}` };
    if (!window.confirm(`${words[name]}?`)) return;
    try {
      const r = await api.linkCommand(this.id, name, mode);
      this.result.textContent = `${name}${mode ? ` ${mode}` : ""}: ${r.result.replace("MAV_RESULT_", "").toLowerCase()}`;
    } catch (err) {
      this.result.textContent = `${name} failed: ${err.message}`;
    }
  }

  async close() {
    if (!this.id) return;
    this.source?.close();
    try {
      await api.closeLink(this.id);
    } catch (err) {
      toast(`Cannot close the link: ${err.message}`, "error");
    }
    this.id = null;
    this.link = null;
    this.layer.clearLayers();
    this.layer.remove();
    this.marker = null;
    this.track = null;
    this.ring = null;
    this.heldId = null;
    this.connectButton.hidden = false;
    this.closeButton.hidden = true;
    for (const b of this.actions) b.disabled = true;
    this.status.textContent = "not connected";
  }
}
