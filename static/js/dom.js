// Small DOM helpers so the UI modules read as markup, not as createElement chains.

import { fmtLength } from "./units.js";

/** Create an element: h("button", {class: "x", onclick: fn, title: "..."}, "text", child). */
export function h(tag, attrs = {}, ...children) {
  const el = document.createElement(tag);
  for (const [key, value] of Object.entries(attrs || {})) {
    if (value === undefined || value === null || value === false) continue;
    if (key.startsWith("on") && typeof value === "function") {
      el.addEventListener(key.slice(2), value);
    } else if (key === "class") {
      el.className = value;
    } else if (key === "dataset") {
      Object.assign(el.dataset, value);
    } else if (key === "style" && typeof value === "object") {
      Object.assign(el.style, value);
    } else if (key === "value" && tag === "textarea") {
      el.value = value; // a textarea has no value attribute: its text is its content
    } else if (key in el && typeof value !== "string") {
      el[key] = value;
    } else {
      el.setAttribute(key, value === true ? "" : String(value));
    }
  }
  for (const child of children.flat()) {
    if (child === null || child === undefined || child === false) continue;
    el.append(child instanceof Node ? child : document.createTextNode(String(child)));
  }
  return el;
}

/** Replace all children of el. */
export function setChildren(el, ...children) {
  el.replaceChildren();
  for (const child of children.flat()) {
    if (child === null || child === undefined || child === false) continue;
    el.append(child instanceof Node ? child : document.createTextNode(String(child)));
  }
}

/** Format a number with a fixed count of decimals, or an em dash for missing values. */
export function fmt(value, decimals = 1) {
  if (value === null || value === undefined || !Number.isFinite(value)) return "—";
  return value.toFixed(decimals);
}

/** Format seconds as h:mm:ss or m:ss. */
export function fmtDuration(seconds) {
  if (seconds === null || seconds === undefined || !Number.isFinite(seconds)) return "—";
  const s = Math.round(seconds);
  const hours = Math.floor(s / 3600);
  const minutes = Math.floor((s % 3600) / 60);
  const secs = String(s % 60).padStart(2, "0");
  return hours > 0 ? `${hours}:${String(minutes).padStart(2, "0")}:${secs}` : `${minutes}:${secs}`;
}

/** Format metres as m or km (ft or mi when the user chose imperial units). */
export function fmtDistance(metres) {
  return fmtLength(metres);
}

/** Call fn at most once per wait_ms after the last call. */
export function debounce(fn, waitMs) {
  let timer = null;
  const wrapped = (...args) => {
    clearTimeout(timer);
    timer = setTimeout(() => fn(...args), waitMs);
  };
  wrapped.cancel = () => clearTimeout(timer);
  wrapped.flush = (...args) => {
    clearTimeout(timer);
    fn(...args);
  };
  return wrapped;
}

/** Show a transient message in the status line at the bottom of the page. */
export function toast(message, kind = "info", { sticky = false } = {}) {
  const box = document.getElementById("toasts");
  if (!box) return { close() {} };
  const item = h("div", { class: `toast toast-${kind}`, role: "status" }, message);
  box.append(item);
  // A sticky toast ("Uploading…") stays until its work ends and close() takes it away: one
  // that timed out first, or stayed beside the answer, said what was no longer so.
  if (!sticky) setTimeout(() => item.remove(), kind === "error" ? 9000 : 4000);
  return { close: () => item.remove() };
}

/** Escape text for the HTML strings Leaflet tooltips and popups take. */
export function escapeHtml(text) {
  return String(text).replace(/[&<>"']/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&#39;" })[c]);
}
