// Camera images of an imported robot log (GET /api/runs/{id}/images), shown where they were
// taken: a thumbnail on the map at the pose, pointing the way the camera looked; its popup
// shows the picture larger with the time, and moves the run's slider there. An event's popup
// on the map shows the picture nearest the event (nearest).

import { api } from "./api.js";

/* global L */

// An event's popup shows a picture taken this close to it (a robot at 1 m/s has moved a few
// metres by then, still in view of the same spot); farther off the picture is of elsewhere.
export const NEAREST_PICTURE_S = 3;

export class RunImages {
  constructor(map, onSeek) {
    this.map = map;
    this.onSeek = onSeek;
    this.layer = L.layerGroup();
    this.images = [];
  }

  /** The picture taken nearest t_s, if one was taken within NEAREST_PICTURE_S of it. */
  nearest(tS, withinS = NEAREST_PICTURE_S) {
    let best = null;
    for (const im of this.images) {
      if (Math.abs(im.t_s - tS) <= withinS && (!best || Math.abs(im.t_s - tS) < Math.abs(best.t_s - tS))) best = im;
    }
    return best;
  }

  clear() {
    this.layer.clearLayers();
    this.layer.remove();
    this.images = [];
  }

  /** Show run runId's pictures; an aborted `signal` (another run opened) draws nothing. */
  async show(runId, signal) {
    this.clear();
    let images = [];
    try {
      images = (await api.images(runId, signal)).images || [];
    } catch {
      return 0; // a run without a readable log (its other views say why), or aborted
    }
    if (signal?.aborted) return 0;
    this.images = images;
    for (const im of images) {
      const html = `<img class="run-thumb" src="${im.url}" alt="camera at ${im.t_s} s" loading="lazy">`
        + `<span class="run-thumb-dir" style="transform: rotate(${im.heading_deg}deg)">▲</span>`;
      const icon = L.divIcon({ className: "run-thumb-icon", html, iconSize: [48, 36], iconAnchor: [24, 18] });
      const popup = document.createElement("div");
      popup.className = "run-thumb-popup";
      const big = document.createElement("img");
      big.src = im.url;
      big.alt = `camera at ${im.t_s} s`;
      const caption = document.createElement("div");
      caption.textContent = `camera · t = ${im.t_s.toFixed(1)} s · heading ${Math.round(im.heading_deg)}°`;
      popup.append(big, caption);
      L.marker([im.lat, im.lon], { icon, pane: "runPane", keyboard: false, title: `camera at ${im.t_s} s` })
        .bindPopup(popup, { maxWidth: 360 })
        .on("click", () => this.onSeek?.(im.t_s))
        .addTo(this.layer);
    }
    if (images.length) this.layer.addTo(this.map);
    return images.length;
  }
}
