// Several waypoints of the route under edit selected at once, as in QGroundControl: Shift+click
// a waypoint (or a table row) adds or removes it, Shift+drag on the map draws a box around
// some. Dragging one of them moves them all, Delete removes them all, each as one undo step.

const MIN_BOX_PX = 4; // a smaller Shift+drag is a click

export class MultiSelect {
  /** app: map, routes (RouteLayers), table (WaypointTable), onChange(marked) */
  constructor(app) {
    this.app = app;
    this.marked = new Set();
    this.box = null;
    const container = app.map.getContainer();
    this.boxEl = document.createElement("div");
    this.boxEl.className = "select-box";
    this.boxEl.hidden = true;
    container.append(this.boxEl);
    // Capture phase: the box must start before Leaflet's own drag handler pans the map.
    container.addEventListener("mousedown", (e) => this._down(e), true);
  }

  /** The marked indices in route order. */
  get indices() {
    return [...this.marked].sort((a, b) => a - b);
  }

  get size() {
    return this.marked.size;
  }

  /** Add waypoint i to the selection, or take it out. */
  toggle(i) {
    if (this.marked.has(i)) this.marked.delete(i);
    else this.marked.add(i);
    this._changed();
  }

  /** Add indices to the selection. */
  add(indices) {
    for (const i of indices) this.marked.add(i);
    this._changed();
  }

  clear() {
    if (!this.marked.size) return;
    this.marked.clear();
    this._changed();
  }

  /** True right after a box ended: the click that ends it must not add or deselect anything. */
  get justBoxed() {
    return this._justBoxed === true;
  }

  _changed() {
    this.app.routes.setMarked(this.marked);
    this.app.table.setMarked(this.marked);
    this.app.onSelectionChange?.(this.marked);
  }

  _down(e) {
    if (!e.shiftKey || e.button !== 0) return;
    if (e.target.closest(".leaflet-control, .toolbar, .context-menu")) return;
    const map = this.app.map;
    const rect = map.getContainer().getBoundingClientRect();
    const start = { x: e.clientX - rect.left, y: e.clientY - rect.top };
    // Shift+click on a waypoint toggles it (the marker's own click); elsewhere a box starts.
    if (this.app.routes.waypointAt(start) >= 0) return;
    e.stopPropagation();
    e.preventDefault();
    this.box = { start, end: start };
    const move = (ev) => {
      this.box.end = { x: ev.clientX - rect.left, y: ev.clientY - rect.top };
      this._drawBox();
    };
    const up = () => {
      document.removeEventListener("mousemove", move, true);
      document.removeEventListener("mouseup", up, true);
      const { start: a, end: b } = this.box;
      this.box = null;
      this.boxEl.hidden = true;
      if (Math.abs(a.x - b.x) < MIN_BOX_PX && Math.abs(a.y - b.y) < MIN_BOX_PX) return;
      this._justBoxed = true;
      setTimeout(() => (this._justBoxed = false), 0);
      this.add(this.app.routes.waypointsInBox(a.x, a.y, b.x, b.y));
    };
    document.addEventListener("mousemove", move, true);
    document.addEventListener("mouseup", up, true);
  }

  _drawBox() {
    const { start: a, end: b } = this.box;
    Object.assign(this.boxEl.style, {
      left: `${Math.min(a.x, b.x)}px`,
      top: `${Math.min(a.y, b.y)}px`,
      width: `${Math.abs(a.x - b.x)}px`,
      height: `${Math.abs(a.y - b.y)}px`,
    });
    this.boxEl.hidden = false;
  }
}
