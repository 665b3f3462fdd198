// The HTTP client of the campaign routes (one function per endpoint), errors as api.js's ApiError.

import { ApiError } from "./api.js";

const enc = encodeURIComponent;

async function call(method, url, json) {
  const init = { method, headers: {} };
  if (json !== undefined) {
    init.body = JSON.stringify(json);
    init.headers["content-type"] = "application/json";
  }
  const response = await fetch(url, init);
  const type = response.headers.get("content-type") || "";
  const payload = type.includes("json") ? await response.json().catch(() => null) : await response.text();
  if (!response.ok) {
    const detail = payload && typeof payload === "object" && "detail" in payload ? payload.detail : payload;
    throw new ApiError(response.status, detail, response);
  }
  return payload;
}

export const campaignApi = {
  /** Start a campaign: {runs, seed, vary: ["KEY=SPEC", ...]} -> {id, status, mission_id, runs}. */
  start: (missionId, spec) => call("POST", `/api/missions/${enc(missionId)}/campaigns`, spec),
  list: (missionId) => call("GET", `/api/missions/${enc(missionId)}/campaigns`),
  get: (id) => call("GET", `/api/campaigns/${enc(id)}`),
  runs: (id) => call("GET", `/api/campaigns/${enc(id)}/runs`),
  failures: (id) => call("GET", `/api/campaigns/${enc(id)}/failures`),
  cancel: (id) => call("POST", `/api/campaigns/${enc(id)}/cancel`),
  /** Re-simulate run `index` with its log: -> {id (a run id), ...}. */
  replay: (id, index) => call("POST", `/api/campaigns/${enc(id)}/runs/${index}/replay`),
  csvUrl: (id) => `/api/campaigns/${enc(id)}/runs?format=csv`,
};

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
