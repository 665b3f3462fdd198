// The right-click menu of the map and of waypoints, as QGroundControl and Mission Planner have
// one: a short list of actions at the pointer; any click elsewhere, Esc or a map move closes it.

import { h } from "./dom.js";

export class ContextMenu {
  /** parent: the element the menu is placed in (the map's wrapper). */
  constructor(map, parent) {
    this.map = map;
    this.el = h("div", { class: "context-menu", id: "context-menu", role: "menu", hidden: true });
    parent.append(this.el);
    this._close = (e) => {
      if (e?.type === "keydown" && e.key !== "Escape") return;
      if (e?.type === "mousedown" && this.el.contains(e.target)) return;
      this.close();
    };
    map.on("movestart zoomstart", () => this.close());
  }

  /** Open at a container point with items [{label, action, title?, danger?}] (null skipped). */
  open(point, title, items) {
    const rows = items.filter(Boolean).map((item) =>
      h("button", {
        role: "menuitem",
        class: item.danger ? "danger" : "",
        title: item.title ?? "",
        dataset: { action: item.id },
        onclick: () => {
          this.close();
          item.action();
        },
      }, item.label));
    this.el.replaceChildren(h("div", { class: "context-title" }, title), ...rows);
    this.el.hidden = false;
    // Kept inside the map: near the right or bottom edge it opens to the left or upwards.
    const size = this.map.getSize();
    const w = this.el.offsetWidth;
    const ht = this.el.offsetHeight;
    this.el.style.left = `${Math.min(point.x, size.x - w - 4)}px`;
    this.el.style.top = `${Math.min(point.y, size.y - ht - 4)}px`;
    setTimeout(() => {
      document.addEventListener("mousedown", this._close, true);
      document.addEventListener("keydown", this._close, true);
    }, 0);
  }

  close() {
    if (this.el.hidden) return;
    this.el.hidden = true;
    document.removeEventListener("mousedown", this._close, true);
    document.removeEventListener("keydown", this._close, true);
  }

  get isOpen() {
    return !this.el.hidden;
  }
}
