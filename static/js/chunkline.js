// A long polyline drawn as chunks of CHUNK_POINTS points on a canvas. Leaflet's canvas repaints
// the bounds of a changed path; one route-long path makes every edit repaint (and hand to the
// compositor) the whole route, while a chunk keeps an append or a drag to a small rectangle.

const L = window.L;
const CHUNK_POINTS = 32;

export class ChunkedLine {
  constructor(group, renderer) {
    this.group = group;
    this.renderer = renderer;
    this.latlngs = []; // every point, owned here; chunk c draws [c*K, (c+1)*K] (shared ends)
    this.chunks = [];
    this.style = {};
  }

  /** Note that points in [from, to) of this.latlngs changed; when the count changed, pass to = length. */
  refresh(from, to) {
    const n = this.latlngs.length;
    const count = Math.max(1, Math.ceil((n - 1) / CHUNK_POINTS));
    const before = this.chunks.length;
    while (this.chunks.length < count) {
      const chunk = L.polyline([], { ...this.style, renderer: this.renderer, interactive: false });
      chunk.addTo(this.group);
      chunk.bringToBack();
      this.chunks.push(chunk);
    }
    while (this.chunks.length > count) this.chunks.pop().remove();
    const first = Math.max(0, Math.floor((from - 1) / CHUNK_POINTS));
    const last = Math.min(count - 1, Math.max(first, Math.floor(Math.max(0, to - 1) / CHUNK_POINTS)));
    for (let c = first; c < count; c++) {
      if (c > last && c < before) continue;
      const start = c * CHUNK_POINTS;
      this.chunks[c].setLatLngs(this.latlngs.slice(start, Math.min(start + CHUNK_POINTS, n - 1) + 1));
    }
  }

  /** Move point i (a drag): only the one or two chunks that contain it repaint. */
  movePoint(i, latlng) {
    this.latlngs[i] = latlng;
    this.refresh(i, i + 1);
  }

  setStyle(style) {
    this.style = { ...this.style, ...style };
    for (const chunk of this.chunks) chunk.setStyle(style);
  }

  bringToBack() {
    for (let c = this.chunks.length - 1; c >= 0; c--) this.chunks[c].bringToBack();
  }

  remove() {
    for (const chunk of this.chunks) chunk.remove();
    this.chunks = [];
  }
}
