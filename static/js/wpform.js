// The form for the selected waypoint: name, heading mode and scan settings in full (the table
// shows the common fields inline).

import { h, setChildren } from "./dom.js";

const HEADING_FIELDS = {
  "": [],
  along_track: [["offset_deg", "offset °", 0]],
  hold: [["heading_deg", "compass °", 0]],
  look_at: [["lat", "lat", null], ["lon", "lon", null]],
  pan: [["amplitude_deg", "amplitude °", 45], ["period_s", "period s", 8]],
  spin: [["rate_deg_s", "rate °/s (cw +)", 30]],
};

function field(label, input) {
  return h("label", { class: "field" }, h("span", {}, label), input);
}

/** Render the form for waypoint i of route into container; onPatch(patch, label) applies edits. */
export function renderWaypointForm(container, route, i, onPatch) {
  const wp = route?.waypoints[i];
  if (!wp) {
    setChildren(container, h("p", { class: "hint" }, "Select a waypoint on the map or in the table to edit its name, heading and scan."));
    return;
  }
  const num = (value, fallback) => (value === "" || value === null ? fallback : Number(value));
  const mode = wp.heading?.mode ?? "";
  const headingInputs = HEADING_FIELDS[mode].map(([key, label, fallback]) =>
    field(
      label,
      h("input", {
        type: "number",
        step: "any",
        value: wp.heading?.[key] ?? fallback ?? "",
        onchange: (e) => onPatch({ heading: { ...wp.heading, [key]: num(e.target.value, fallback) } }, `heading of waypoint ${i + 1}`),
      }),
    ),
  );
  const modeSelect = h(
    "select",
    {
      onchange: (e) => {
        const m = e.target.value;
        if (!m) return onPatch({ heading: undefined }, `heading of waypoint ${i + 1}`);
        const heading = { mode: m };
        for (const [key, , fallback] of HEADING_FIELDS[m]) heading[key] = fallback ?? (key === "lat" ? wp.lat : wp.lon);
        onPatch({ heading }, `heading of waypoint ${i + 1}`);
      },
    },
    ...Object.keys(HEADING_FIELDS).map((m) =>
      h("option", { value: m, selected: m === mode }, m === "" ? "route default" : m.replace("_", " ")),
    ),
  );
  const scan = wp.scan;
  const scanInputs = scan
    ? [
        ["sweep_deg", "sweep °", 360],
        ["center_deg", "centre ° (empty: arrival)", null],
        ["rate_deg_s", "rate °/s", 30],
        ["frame_step_deg", "frame every °", null],
      ].map(([key, label, fallback]) =>
        field(
          label,
          h("input", {
            type: "number",
            step: "any",
            value: scan[key] ?? "",
            onchange: (e) => {
              const next = { ...scan, [key]: num(e.target.value, fallback) };
              if (next[key] === null) delete next[key];
              onPatch({ scan: next }, `scan of waypoint ${i + 1}`);
            },
          }),
        ),
      )
    : [];
  setChildren(
    container,
    h("h3", {}, `Waypoint ${i + 1} of ${route.waypoints.length}`),
    field("name", h("input", { type: "text", value: wp.name || "", onchange: (e) => onPatch({ name: e.target.value }, `rename waypoint ${i + 1}`) })),
    h("div", { class: "row" }, field("heading", modeSelect), ...headingInputs),
    h(
      "div",
      { class: "row" },
      h(
        "label",
        { class: "check" },
        h("input", {
          type: "checkbox",
          checked: Boolean(scan),
          onchange: (e) => onPatch({ scan: e.target.checked ? { sweep_deg: 360, rate_deg_s: 30 } : undefined }, `scan at waypoint ${i + 1}`),
        }),
        " scan here",
      ),
      scan ? h("span", { class: "hint" }, `${(scan.sweep_deg / scan.rate_deg_s).toFixed(0)} s`) : null,
    ),
    h("div", { class: "row" }, ...scanInputs),
  );
}
