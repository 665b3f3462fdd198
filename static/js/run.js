// The Run tab: start a simulation of the saved mission, follow its progress (SSE), cancel it,
// list the mission's runs, open one on the map with the slider and plots, upload a robot's MCAP
// log, and open the 3D replay.

import { api } from "./api.js";
import { confirmDespiteErrors } from "./checks.js";
import { fmt, fmtDistance, fmtDuration, h, setChildren, toast } from "./dom.js";
import { ComparePanel } from "./compare.js";
import { RunImages } from "./images.js";
import { RunPlots } from "./plots.js";
import { RunOverlay } from "./results.js";
import { outcomeClass, outcomeText, runStateClass, runStateText } from "./outcome.js";

const FINISHED = new Set(["completed", "failed", "cancelled", "canceled", "interrupted", "error", "imported"]);

export class RunPanel {
  constructor(container, app) {
    this.app = app;
    this.overlay = new RunOverlay(app.map);
    this.current = null; // run record shown
    this.stream = null;
    this.seedInput = h("input", { type: "number", id: "run-seed", value: 1, min: 0, step: 1, title: "random seed: same mission and seed give the same run" });
    this.runButton = h("button", { id: "btn-run", class: "primary", onclick: () => this.start(), title: "simulate the saved mission" }, "▶ Run simulation");
    this.cancelButton = h("button", { id: "btn-cancel-run", onclick: () => this.cancel(), hidden: true }, "■ Cancel");
    this.progress = h("progress", { id: "run-progress", max: 1, value: 0, hidden: true });
    this.status = h("div", { id: "run-status", class: "run-status", role: "status" });
    this.listEl = h("div", { id: "run-list" });
    this.summaryEl = h("div", { id: "run-summary" });
    this.slider = h("input", { type: "range", id: "run-slider", min: 0, max: 0, value: 0, disabled: true, oninput: (e) => this._slide(Number(e.target.value)), title: "time along the run" });
    this.timeEl = h("span", { id: "run-time", class: "run-time" }, "");
    this.playButton = h("button", { id: "btn-play", class: "icon", title: "play the run (Space pauses when the slider has the focus)", disabled: true, onclick: () => this.togglePlay() }, "▶");
    this.speedSelect = h("select", { id: "play-speed", title: "playback speed" }, [10, 30, 100].map((x) => h("option", { value: x, selected: x === 30 }, `×${x}`)));
    this.replayEl = h("div", { class: "replay" });
    this.plotsEl = h("div", { class: "plots", id: "run-plots" });
    this.eventsEl = h("div", { class: "run-events", id: "run-events" });
    this.showResults = h("input", { type: "checkbox", checked: true, id: "run-show", onchange: (e) => this.overlay.setVisible(e.target.checked) });
    this.plots = new RunPlots(this.plotsEl, (t) => this.seek(t));
    this.compare = new ComparePanel(app.map);
    this.images = new RunImages(app.map, (t) => this.seek(t));
    this.overlay.pictureAt = (t) => this.images.nearest(t);
    this.overlay.knownWorld = () => new Set([...app.history.mission.world.obstacles, ...app.history.mission.world.hazards].map((it) => it.id));
    const upload = h("input", { type: "file", accept: ".mcap,.zip,.db3,.bag", id: "run-upload", onchange: (e) => this.upload(e.target.files) });
    this.topicsInput = h("input", { type: "text", id: "run-upload-topics", placeholder: "topics, e.g. gps=/fix pose=/odom", title: "ROS logs: which topic is which (roles gps, pose, tf, imu, range, image); empty: found by type" });
    this.typestoreInput = h("input", { type: "text", id: "run-upload-typestore", placeholder: "e.g. ros2_humble", title: "rosbag2 bags recorded before Iron store no message definitions: the ROS 2 distro to decode them with; empty: the distro the bag names, else the newest LTS" });
    setChildren(
      container,
      h("section", {}, h("h2", {}, "Simulate"), h("div", { class: "row" }, h("label", { class: "field small" }, h("span", {}, "seed"), this.seedInput), this.runButton, this.cancelButton), this.progress, this.status),
      h("section", {}, h("h2", {}, "Result"), this.summaryEl, h("div", { class: "row slider-row" }, this.playButton, this.slider, this.speedSelect), h("div", {}, this.timeEl), h("label", { class: "check", title: "show the run on the map" }, this.showResults, " results on the map"), this.replayEl, this.compare.el, this.eventsEl, this.plotsEl),
      h("section", {}, h("h2", {}, "Runs of this mission"), this.listEl, h("label", { class: "dropzone small", title: "a log recorded on the robot (or by weed simulate --out) replays like a simulated run" }, upload, h("span", {}, "Upload a robot log to replay: MCAP (ours, Foxglove, ROS 2), a zip of a rosbag2 folder, a ROS 1 .bag")), h("label", { class: "field small" }, h("span", {}, "ROS topics (optional)"), this.topicsInput), h("label", { class: "field small" }, h("span", {}, "ROS 2 distro of a bag without definitions (optional)"), this.typestoreInput)),
    );
  }

  missionChanged() {
    if (this._missionId !== this.app.ui.missionId) {
      // Another mission: nothing of the previous one's run may stay on this tab.
      this._missionId = this.app.ui.missionId;
      this.runningId = null;
      this.stream?.close();
      this.stream = null;
      this.progress.hidden = true;
      this.progress.value = 0;
      this.cancelButton.hidden = true;
      this.status.textContent = "";
      this.status.className = "run-status";
      this._openLatest = true;
    }
    this._dropOpening();
    this.overlay.clear();
    this.current = null;
    this.plots.clear();
    this.compare.clear();
    this.images.clear();
    setChildren(this.summaryEl);
    setChildren(this.eventsEl);
    this.slider.disabled = true;
    this.playButton.disabled = true;
    if (this._playing) this.togglePlay();
    this.timeEl.textContent = "";
    this.replayEl.replaceChildren();
    if (this.app.ui.tab === "run") this.refresh();
  }

  async refresh() {
    const id = this.app.ui.missionId;
    this.runButton.disabled = !id;
    this.runButton.title = id ? "simulate the saved mission" : "save the mission first";
    if (!id) {
      setChildren(this.listEl, h("p", { class: "hint" }, "Save the mission to simulate it."));
      return;
    }
    try {
      let runs = await api.listRuns(id);
      if (!Array.isArray(runs)) runs = runs.runs ?? [];
      if (id !== this.app.ui.missionId) return; // the user moved on while we asked
      setChildren(
        this.listEl,
        runs.length
          ? h("table", { class: "list" }, h("tbody", {}, runs.map((run) =>
              h("tr", { class: run.id === this.current?.id ? "current" : "", dataset: { run: run.id } },
                h("td", {}, h("a", { href: "#", title: `run ${run.id}`, onclick: (e) => { e.preventDefault(); this.open(run.id); } }, runName(run))),
                h("td", { class: `st ${runStateClass(run)}`, dataset: { outcome: run.outcome ?? "" } }, runStateText(run)),
              ))))
          : h("p", { class: "hint" }, "No runs yet."),
      );
      // Reopening a mission shows its latest finished run, as it was left.
      const latest = runs.find((run) => FINISHED.has(run.status) && run.status !== "cancelled");
      if (this._openLatest && !this.current && latest) {
        this._openLatest = false;
        await this.open(latest.id);
      }
      this._openLatest = false;
    } catch (err) {
      setChildren(this.listEl, h("p", { class: "error" }, `Cannot list runs: ${err.message}`));
    }
  }

  async start() {
    const app = this.app;
    if (app.history.dirty) {
      // Saving makes a revision: say so rather than doing it behind the user's back.
      if (!window.confirm("The mission has unsaved changes. Save them as a new revision and run it?")) return;
      if (!(await app.session.save())) return;
    }
    if (!(await confirmDespiteErrors(app.checks, "Run it anyway?"))) return;
    if (!app.ui.missionId) return;
    const seed = Number(this.seedInput.value) || 0;
    try {
      const run = await api.startRun(app.ui.missionId, seed);
      this._follow(run.id);
      this.refresh();
    } catch (err) {
      this.status.textContent = `Cannot start: ${err.message}`;
      this.status.className = "run-status error";
    }
  }

  async cancel() {
    if (!this.runningId) return;
    try {
      await api.cancelRun(this.runningId);
    } catch (err) {
      toast(`Cannot cancel: ${err.message}`, "error");
    }
  }

  _follow(runId) {
    this.runningId = runId;
    this.stream?.close();
    this.progress.hidden = false;
    this.progress.value = 0;
    this.cancelButton.hidden = false;
    this.runButton.disabled = true;
    this.status.className = "run-status";
    this.status.textContent = "Queued…";
    let lastStatus = "queued";
    const onUpdate = (data) => {
      if (this.runningId !== runId) return; // a stream of a run this tab no longer follows
      const p = Number(data.progress);
      const status = data.status || "running";
      // A cancelled run stopped short: its "progress" is not a share of the mission done.
      // So is a mission that failed: 100 % would say it was done.
      const finished = FINISHED.has(status);
      const active = !finished;
      const showP = Number.isFinite(p) && active;
      if (showP) this.progress.value = p > 1 ? p / 100 : p;
      const simT = data.sim_time_s ?? data.t_s;
      const time = Number.isFinite(simT) ? ` · t = ${fmt(simT, 0)} s` : "";
      if (active) {
        this.status.textContent = `${status}${showP ? ` · ${Math.round((p > 1 ? p : p * 100))} %` : ""}${time}`;
      }
      if (status !== lastStatus) {
        lastStatus = status;
        if (active) this.refresh(); // the list says "running", not "queued"
      }
      if (finished) this._finished(runId, status, data, time);
    };
    const source = new EventSource(api.runStreamUrl(runId));
    this.stream = source;
    const handler = (e) => {
      try {
        onUpdate(JSON.parse(e.data));
      } catch {
        /* a keep-alive or non-JSON line */
      }
    };
    source.onmessage = handler;
    for (const name of ["progress", "status", "done", "end", "completed", "failed", "cancelled"]) source.addEventListener(name, handler);
    // If the stream breaks (proxy, restart), fall back to polling the run.
    source.onerror = () => {
      source.close();
      if (this.runningId === runId) this._poll(runId, onUpdate);
    };
  }

  async _poll(runId, onUpdate) {
    while (this.runningId === runId) {
      try {
        onUpdate(await api.getRun(runId));
      } catch {
        /* keep trying */
      }
      await new Promise((r) => setTimeout(r, 700));
    }
  }

  async _finished(runId, status, data, time) {
    if (this.runningId !== runId) return;
    this.runningId = null;
    this.stream?.close();
    this.stream = null;
    this.cancelButton.hidden = true;
    this.runButton.disabled = false;
    // The job has ended; what the line says is the mission's outcome (the stream's end event
    // and the run record carry it), never the job's "completed".
    let outcome = data?.outcome;
    if (outcome === undefined) outcome = (await api.getRun(runId).catch(() => null))?.outcome ?? null;
    if (outcome === "completed") this.progress.value = 1;
    this.status.textContent = `${outcome ? outcomeText(outcome) : status}${time ?? ""}`;
    this.status.className = `run-status ${outcome ? outcomeClass(outcome) : `st-${status}`}`;
    this.status.dataset.outcome = outcome ?? "";
    this.refresh();
    if (status !== "cancelled" && status !== "canceled") this.open(runId);
  }

  /** Abort the answers of the run being opened: the tab moved on to another run or mission. */
  _dropOpening() {
    this._opening?.abort();
    this._opening = null;
  }

  /** Show run runId on the map, with summary, slider and plots. */
  async open(runId) {
    // Every view of the run (summary, track, events, plots, pictures, comparison) comes from
    // this one opening: opening another aborts it, and nothing of it is drawn after that.
    this._dropOpening();
    const opening = new AbortController();
    this._opening = opening;
    const signal = opening.signal;
    let run;
    try {
      run = await api.getRun(runId, signal);
    } catch (err) {
      if (!signal.aborted) toast(`Cannot open run: ${err.message}`, "error");
      return;
    }
    if (signal.aborted) return;
    this.current = run;
    this._summary(run);
    this.timeEl.textContent = "loading the track…";
    try {
      const [trajectory, track, series] = await Promise.all([
        api.trajectory(runId, signal),
        api.track(runId, 5000, signal).catch(() => null),
        api.series(runId, 2000, signal).catch(() => null),
      ]);
      if (signal.aborted) return;
      const counts = this.overlay.show(trajectory, track);
      this.showResults.checked = true;
      this._eventLegend(counts);
      this._eventList();
      const b = this.overlay.bounds();
      if (b) this.app.map.fitBounds(b.pad(0.1), { maxZoom: 20 });
      const n = track?.t_s?.length ?? 0;
      this.slider.max = Math.max(0, n - 1);
      this.slider.value = 0;
      this.slider.disabled = n === 0;
      this.playButton.disabled = n === 0;
      if (series) this.plots.show(series);
      this._slide(0);
      this.images.show(runId, signal);
    } catch (err) {
      if (signal.aborted) return;
      setChildren(this.summaryEl, h("p", { class: "error" }, `Run ${runId}: ${err.message}`));
    }
    this._replayButton(runId);
    this.refresh();
    const others = run.mission_id ? await api.listRuns(run.mission_id, signal).catch(() => []) : [];
    if (signal.aborted) return;
    this.compare.show(run, Array.isArray(others) ? others : others.runs ?? [], signal);
  }

  /** Play the run from the slider's time at the chosen speed; again pauses. */
  togglePlay() {
    if (this._playing) {
      cancelAnimationFrame(this._playing);
      this._playing = null;
      this.playButton.textContent = "▶";
      return;
    }
    const t = this.overlay.track?.t_s;
    if (!t?.length) return;
    if (Number(this.slider.value) >= t.length - 1) this.slider.value = 0;
    let simT = t[Number(this.slider.value)];
    let last = performance.now();
    this.playButton.textContent = "❚❚";
    const step = (now) => {
      simT += ((now - last) / 1000) * Number(this.speedSelect.value);
      last = now;
      const i = this.overlay.indexAt(simT);
      this.slider.value = i;
      this._slide(i);
      if (i >= t.length - 1) {
        this._playing = null;
        this.playButton.textContent = "▶";
        return;
      }
      this._playing = requestAnimationFrame(step);
    };
    this._playing = requestAnimationFrame(step);
  }

  /** The slider's time, s from the run's first sample (the replay's clock), or null. */
  sliderTime() {
    const t = this.overlay.track?.t_s;
    if (!t?.length) return null;
    const v = t[Number(this.slider.value)] - t[0];
    return Number.isFinite(v) ? Math.max(0, v) : null;
  }

  seek(tS) {
    const i = this.overlay.indexAt(tS);
    this.slider.value = i;
    this._slide(i);
  }

  _slide(i) {
    const state = this.overlay.setIndex(i);
    if (!state) return;
    this.timeEl.textContent = `t = ${fmt(state.t_s, 1)} s · heading ${fmt(state.heading_deg, 0)}°`;
    this.plots.setTime(state.t_s);
  }

  _summary(run) {
    const s = run.summary || {};
    const name = (id) => routeLabel(this.app.history.mission, id);
    const rows = [
      ["outcome", runStateText(run)],
      // The job, when it says more than "ran to its end": an imported log, a cancelled run.
      ...(run.status !== "completed" && run.status !== run.outcome ? [["run", run.status]] : []),
      ["simulated time", fmtDuration(s.sim_time_s)],
      ["distance", fmtDistance(s.distance_m)],
      ["waypoints reached", formatCounts(s.waypoints_reached, name)],
      ["route switches", Array.isArray(s.route_switches) ? s.route_switches.map((w) => `${fmt(w.t_s, 0)} s: ${name(w.from)} → ${name(w.to)} (${w.reason})`).join("; ") || "none" : "—"],
      ["targets identified", Array.isArray(s.targets_identified) ? s.targets_identified.map((t) => `${t.id} at ${fmt(t.t_s, 0)} s`).join(", ") || "none" : "—"],
    ];
    if (s.avoidances !== undefined) rows.push(["avoidances", s.avoidances]);
    if (s.peak_driver_temp_c !== undefined) rows.push(["peak driver temperature", `${fmt(s.peak_driver_temp_c, 1)} °C`]);
    if (s.derated_time_s !== undefined) rows.push(["derated for", fmtDuration(s.derated_time_s)]);
    // null: no obstacle ever came within the simulator's watch distance ("— m" read as broken)
    if (s.min_clearance_m !== undefined) rows.push(["closest to an obstacle", s.min_clearance_m === null ? "none came near" : `${fmt(s.min_clearance_m, 2)} m`]);
    // an imported log: what the import skipped or assumed (topics not read, the typestore)
    const imported = s.import || {};
    if (imported.typestore) rows.push(["message types from", imported.typestore]);
    if (Array.isArray(imported.notes) && imported.notes.length) rows.push(["import notes", imported.notes.join("; ")]);
    if (run.error) rows.push(["error", run.error]);
    setChildren(this.summaryEl, h("table", { class: "kv" }, h("tbody", {}, rows.map(([k, v]) => h("tr", {}, h("th", {}, k), h("td", {}, String(v)))))), h("div", { id: "event-legend", class: "event-legend" }));
  }

  _eventList() {
    const events = this.overlay.events.filter((e) => e.cls !== "start" && e.cls !== "end");
    setChildren(
      this.eventsEl,
      events.length
        ? h("details", { open: events.length <= 12 }, h("summary", {}, `Events (${events.length})`),
            h("ul", { class: "event-list" }, events.map((e) =>
              h("li", { class: `evl-${e.cls}`, title: "show on the map and move the slider there", onclick: () => { this.seek(e.t_s); e.marker.openPopup(); } },
                h("span", { class: "ev-glyph" }, e.glyph), ` ${fmt(e.t_s, 1)} s · ${e.label}`, e.message ? h("span", { class: "hint" }, ` — ${e.message}`) : null))))
        : null,
    );
  }

  _eventLegend(counts) {
    const el = document.getElementById("event-legend");
    if (!el) return;
    setChildren(el, Object.entries(counts).map(([label, n]) => h("span", { class: "chip" }, `${label} × ${n}`)));
  }

  // The service loads the run into the 3D replay and answers with the URL that opens it.
  _replayButton(runId) {
    const id = encodeURIComponent(runId);
    const note = h("span", { class: "hint", id: "replay-note" });
    const open = async () => {
      const tab = window.open("about:blank", "_blank"); // opened now, before the await, so no popup blocker
      note.textContent = "starting the 3D replay…";
      try {
        // The replay opens at the time the slider shows, not at the start.
        const { url } = await api.openReplay(runId, this.sliderTime());
        note.textContent = "";
        if (tab) tab.location.href = url;
        else window.open(url, "_blank");
      } catch (err) {
        tab?.close();
        note.textContent = `3D replay unavailable: ${err.message}. Download the log and run \`weed replay RUN.mcap\`, or download the replay page.`;
      }
    };
    setChildren(
      this.replayEl,
      h("button", { id: "btn-replay", title: "open the run in the 3D replay (a new tab)", onclick: open }, "Open 3D replay"),
      h("a", { class: "button", href: `/api/runs/${id}/replay.html`, download: `${runId}-replay.html`, title: "a self-contained 3D replay page that opens from disk" }, "⬇ replay page"),
      h("a", { class: "button", href: api.logUrl(runId), download: `run-${runId}.mcap`, title: "MCAP log; opens in Foxglove" }, "⬇ MCAP log"),
      note,
    );
  }

  async upload(files) {
    const file = files?.[0];
    if (!file) return;
    try {
      const run = await api.importRun(file, this.app.ui.missionId, this.topicsInput.value.trim(), this.typestoreInput.value.trim());
      toast(`Uploaded ${file.name}`, "ok");
      await this.open(run.id);
    } catch (err) {
      toast(`Cannot read ${file.name}: ${err.message}`, "error");
      setChildren(this.summaryEl, h("div", { class: "error-box" }, `Cannot read ${file.name}: ${err.message}`));
    }
  }
}

/** Name a run as a user tells runs apart: when it was made and with which seed. */
function runName(run) {
  const when = run.created_at ? new Date(run.created_at).toLocaleString([], { dateStyle: "short", timeStyle: "short" }) : "";
  const how = run.seed !== undefined && run.seed !== null ? `seed ${run.seed}` : run.source || "imported";
  return [when, how].filter(Boolean).join(" · ") || `run ${String(run.id).slice(0, 8)}`;
}

/** A route as the user named it, its id in brackets; the id alone when it has no other name. */
export function routeLabel(mission, id) {
  const route = mission?.routes?.find((r) => r.id === id);
  return route?.name && route.name !== id ? `${route.name} (${id})` : String(id);
}

/** A count or a {route id: count} object as text, routes named by name(id). */
function formatCounts(value, name = String) {
  if (value === null || value === undefined) return "—";
  if (typeof value === "object") return Object.entries(value).map(([k, v]) => `${name(k)}: ${v}`).join(", ") || "none";
  return String(value);
}
