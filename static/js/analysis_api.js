// The HTTP client of the campaign routes (one function per endpoint), errors as api.js's ApiError.

import { call as send } from "./api.js";

const enc = encodeURIComponent;

const call = async (method, url, json) => (await send(method, url, json)).payload;

export const campaignApi = {
  /** Start a campaign: {runs, seed, vary: ["KEY=SPEC", ...]} -> {id, status, mission_id, runs}. */
  start: (missionId, spec) => call("POST", `/api/missions/${enc(missionId)}/campaigns`, spec),
  list: (missionId) => call("GET", `/api/missions/${enc(missionId)}/campaigns`),
  get: (id) => call("GET", `/api/campaigns/${enc(id)}`),
  /** The finished runs; with `after`, only those stored after that `seq` (in the order stored). */
  runs: (id, after = null) => call("GET", `/api/campaigns/${enc(id)}/runs${after === null ? "" : `?after=${after}`}`),
  failures: (id) => call("GET", `/api/campaigns/${enc(id)}/failures`),
  cancel: (id) => call("POST", `/api/campaigns/${enc(id)}/cancel`),
  /** Delete an ended campaign and its rows (409 while it runs: cancel it first). */
  remove: (id) => call("DELETE", `/api/campaigns/${enc(id)}`),
  /** Re-simulate run `index` with its log: -> {id (a run id), ...}. */
  replay: (id, index) => call("POST", `/api/campaigns/${enc(id)}/runs/${index}/replay`),
  csvUrl: (id) => `/api/campaigns/${enc(id)}/runs?format=csv`,
};

/**
 * The rows of one campaign as the page has them: the first load fetches them all, later loads
 * only those stored since (`?after=seq`), so a live redraw of a long campaign costs what is new.
 */
export class CampaignRows {
  constructor() {
    this.id = null;
    this.byIndex = new Map();
    this.seq = 0;
  }

  /** Fetch what is new for campaign `id` (everything when it is another campaign); the rows by index. */
  async load(id) {
    if (id !== this.id) {
      this.id = id;
      this.byIndex = new Map();
      this.seq = 0;
    }
    const fresh = await campaignApi.runs(id, this.seq || null);
    if (this.id !== id) return this.rows(); // another campaign was opened meanwhile
    for (const r of fresh) {
      this.byIndex.set(r.index, r);
      if (r.seq > this.seq) this.seq = r.seq;
    }
    return this.rows();
  }

  /** The rows in index order. */
  rows() {
    return [...this.byIndex.values()].sort((a, b) => a.index - b.index);
  }

  /** Forget the rows (the campaign was deleted). */
  clear() {
    this.id = null;
    this.byIndex = new Map();
    this.seq = 0;
  }
}

/** Where the failed and error runs ended, as the GeoJSON of GET /api/campaigns/{id}/failures. */
export function failuresOf(rows) {
  const features = [];
  let unlocated = 0;
  for (const r of rows) {
    if (r.status === "completed") continue;
    if (r.end_lon === null || r.end_lon === undefined || r.end_lat === null || r.end_lat === undefined) {
      unlocated += 1;
      continue;
    }
    features.push({
      type: "Feature",
      geometry: { type: "Point", coordinates: [r.end_lon, r.end_lat] },
      properties: { role: "failure", index: r.index, seed: r.seed, status: r.status, reason: r.reason ?? null, sim_time_s: r.sim_time_s },
    });
  }
  return { type: "FeatureCollection", features, unlocated };
}

/** The Wilson score interval of k successes in n runs (95 %), as [low, high]; null when n = 0. */
export function wilson(k, n, z = 1.959964) {
  if (!n) return null;
  const p = k / n;
  const z2 = z * z;
  const centre = (p + z2 / (2 * n)) / (1 + z2 / n);
  const half = (z * Math.sqrt((p * (1 - p)) / n + z2 / (4 * n * n))) / (1 + z2 / n);
  return [Math.max(0, centre - half), Math.min(1, centre + half)];
}

/** A rate 0..1 as a whole percentage, or an em dash. */
export function pct(rate, decimals = 0) {
  return rate === null || rate === undefined || !Number.isFinite(rate) ? "—" : `${(rate * 100).toFixed(decimals)} %`;
}
