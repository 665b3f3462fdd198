// The HTTP client: one function per endpoint, errors turned into ApiError with the server's detail.

/** An HTTP error with the status and the server's structured detail (message, problems). */
export class ApiError extends Error {
  constructor(status, detail, response) {
    super(ApiError.describe(status, detail));
    this.status = status;
    this.detail = detail;
    this.response = response;
  }

  /** The problem list of a 4xx body, [] when there is none. */
  get problems() {
    const d = this.detail;
    if (d && typeof d === "object" && Array.isArray(d.problems)) return d.problems;
    if (Array.isArray(d)) return d.map(fastapiProblem);
    return [];
  }

  static describe(status, detail) {
    if (typeof detail === "string") return detail;
    if (detail && typeof detail === "object" && typeof detail.message === "string") {
      return detail.message;
    }
    if (Array.isArray(detail) && detail.length) return `invalid request (${detail.length} problems)`;
    return `HTTP ${status}`;
  }
}

// FastAPI's own 422 bodies list {loc, msg}; shape them like our problems.
function fastapiProblem(entry) {
  const loc = Array.isArray(entry.loc) ? entry.loc.filter((p) => p !== "body") : [];
  return { item: loc.slice(0, -1).join("."), field: String(loc.at(-1) ?? ""), message: entry.msg };
}

async function parseBody(response) {
  const type = response.headers.get("content-type") || "";
  if (type.includes("json")) return response.json();
  return response.text();
}

async function request(method, url, { json, body, headers = {}, signal } = {}) {
  const init = { method, headers: { ...headers }, signal };
  if (json !== undefined) {
    init.body = JSON.stringify(json);
    init.headers["content-type"] = "application/json";
  } else if (body !== undefined) {
    init.body = body;
  }
  const response = await fetch(url, init);
  if (response.status === 401) toSignIn();
  if (!response.ok) {
    let payload = null;
    try {
      payload = await parseBody(response);
    } catch {
      payload = null;
    }
    const detail = payload && typeof payload === "object" && "detail" in payload ? payload.detail : payload;
    throw new ApiError(response.status, detail, response);
  }
  return response;
}

/** Send a request with an optional JSON body: {payload (JSON or text), response}; errors as
 * ApiError. The one client of the routes whose modules keep their own endpoint lists. */
export async function call(method, url, json, headers = {}) {
  const response = await request(method, url, { json, headers });
  const type = response.headers.get("content-type") || "";
  const payload = type.includes("json") ? await response.json().catch(() => null) : await response.text();
  return { payload, response };
}

/** Send the browser to the sign-in page, to come back here afterwards (the session expired,
 * was signed out, or this service requires sign-in). */
export function toSignIn() {
  const here = window.location.pathname + window.location.search + window.location.hash;
  window.location.assign(`/login.html?next=${encodeURIComponent(here)}`);
}

/** GET url as JSON; `signal` (an AbortSignal) drops the answer of a view that moved on. */
async function getJson(url, signal) {
  return (await request("GET", url, { signal })).json();
}

export const api = {
  config: () => getJson("/api/config"),
  session: () => getJson("/api/auth/session"),
  signOut: () => request("POST", "/api/auth/logout"),
  listMissions: () => getJson("/api/missions"),
  async getMission(id) {
    const response = await request("GET", `/api/missions/${encodeURIComponent(id)}`);
    return { ...(await response.json()), etag: response.headers.get("etag") };
  },
  async createMission(mission) {
    const response = await request("POST", "/api/missions", { json: mission });
    return { ...(await response.json()), etag: response.headers.get("etag") };
  },
  async saveMission(id, mission, etag) {
    const headers = etag ? { "if-match": etag } : {};
    const response = await request("PUT", `/api/missions/${encodeURIComponent(id)}`, {
      json: mission,
      headers,
    });
    return { ...(await response.json()), etag: response.headers.get("etag") };
  },
  deleteMission: (id) => request("DELETE", `/api/missions/${encodeURIComponent(id)}`),
  listRevisions: (id) => getJson(`/api/missions/${encodeURIComponent(id)}/revisions`),
  async restoreRevision(id, rev, etag) {
    const url = `/api/missions/${encodeURIComponent(id)}/revisions/${rev}/restore`;
    const response = await request("POST", url, { headers: etag ? { "if-match": etag } : {} });
    return { ...(await response.json()), etag: response.headers.get("etag") };
  },
  async validate(mission, signal) {
    const response = await fetch("/api/missions/validate", {
      method: "POST",
      headers: { "content-type": "application/json" },
      body: JSON.stringify(mission),
      signal,
    });
    const payload = await parseBody(response);
    if (!response.ok && !(payload && typeof payload === "object" && "valid" in payload)) {
      const detail = payload && typeof payload === "object" && "detail" in payload ? payload.detail : payload;
      throw new ApiError(response.status, detail, response);
    }
    return payload;
  },
  /** Upload a mission file; `into` merges it into that stored mission (at revision `etag`). */
  async importMission(file, { polygons = "obstacle", points = "route", into = null, etag = null } = {}) {
    const form = new FormData();
    form.append("file", file, file.name);
    const params = new URLSearchParams();
    if (polygons !== "obstacle") params.set("polygons", polygons);
    if (points !== "route") params.set("points", points);
    if (into) params.set("into", into);
    const query = params.size ? `?${params}` : "";
    const headers = into && etag ? { "if-match": etag } : {};
    const response = await request("POST", `/api/missions/import${query}`, { body: form, headers });
    return { ...(await response.json()), etag: response.headers.get("etag") };
  },
  async exportMission(id, format) {
    const url = `/api/missions/${encodeURIComponent(id)}/export?format=${encodeURIComponent(format)}`;
    const response = await request("GET", url);
    const disposition = response.headers.get("content-disposition") || "";
    const match = /filename\*?=(?:UTF-8'')?"?([^";]+)"?/i.exec(disposition);
    return {
      blob: await response.blob(),
      filename: match ? decodeURIComponent(match[1]) : null,
      dropped: droppedList(response.headers.get("x-weed-dropped")),
    };
  },
  startRun: (missionId, seed) =>
    request("POST", `/api/missions/${encodeURIComponent(missionId)}/runs`, { json: { seed } }).then((r) =>
      r.json(),
    ),
  listRuns: (missionId, signal) => getJson(`/api/missions/${encodeURIComponent(missionId)}/runs`, signal),
  getRun: (runId, signal) => getJson(`/api/runs/${encodeURIComponent(runId)}`, signal),
  cancelRun: (runId) => request("POST", `/api/runs/${encodeURIComponent(runId)}/cancel`),
  // The run views take an AbortSignal: a panel that opens another run aborts the old answers.
  trajectory: (runId, signal) => getJson(`/api/runs/${encodeURIComponent(runId)}/trajectory`, signal),
  series: (runId, maxPoints = 2000, signal = undefined) =>
    getJson(`/api/runs/${encodeURIComponent(runId)}/series?max_points=${maxPoints}`, signal),
  track: (runId, maxPoints = 5000, signal = undefined) =>
    getJson(`/api/runs/${encodeURIComponent(runId)}/track?max_points=${maxPoints}`, signal),
  async importRun(file, missionId, topics, typestore) {
    const form = new FormData();
    form.append("file", file, file.name);
    if (missionId) form.append("mission_id", missionId);
    if (topics) form.append("topics", topics);
    if (typestore) form.append("typestore", typestore);
    return (await request("POST", "/api/runs/import", { body: form })).json();
  },
  images: (runId, signal) => getJson(`/api/runs/${encodeURIComponent(runId)}/images`, signal),
  comparison: (runId, withId, signal) =>
    getJson(`/api/runs/${encodeURIComponent(runId)}/comparison${withId ? `?with=${encodeURIComponent(withId)}` : ""}`, signal),
  openReplay: (runId, tS = null) => getJson(`/api/runs/${encodeURIComponent(runId)}/replay${Number.isFinite(tS) ? `?t=${tS.toFixed(1)}` : ""}`),
  runStreamUrl: (runId) => `/api/runs/${encodeURIComponent(runId)}/stream`,
  openLink: (endpoint, missionId = null) =>
    request("POST", "/api/links", { json: missionId ? { endpoint, mission_id: missionId } : { endpoint } }).then((r) => r.json()),
  linkUpload: (linkId, missionId) =>
    request("POST", `/api/links/${encodeURIComponent(linkId)}/upload`, { json: { mission_id: missionId } }).then((r) => r.json()),
  linkDownload: (linkId) => request("POST", `/api/links/${encodeURIComponent(linkId)}/download`).then((r) => r.json()),
  linkCommand: (linkId, command, mode = null) =>
    request("POST", `/api/links/${encodeURIComponent(linkId)}/command`, { json: mode ? { command, mode } : { command } }).then((r) => r.json()),
  closeLink: (linkId) => request("DELETE", `/api/links/${encodeURIComponent(linkId)}`),
  linkEventsUrl: (linkId) => `/api/links/${encodeURIComponent(linkId)}/events`,
  logUrl: (runId) => `/api/runs/${encodeURIComponent(runId)}/log.mcap`,
};

/** Describe a problem as "item · field: message" for lists. */
// Validation wording of the service's model library, in the words of a planner.
const PLAIN_WORDS = [
  [/^(List|Tuple) should have at least 1 item.*$/i, "needs at least one entry"],
  [/^(List|Tuple) should have at least (\d+) items.*$/i, "needs at least $2 entries"],
  [/^Field required$/i, "is missing"],
];

/** A service problem as one readable line: where (file · item · field) and what. */
export function describeProblem(problem) {
  const where = [problem.file, problem.item, problem.field].filter(Boolean).join(" · ");
  let message = String(problem.message ?? problem);
  for (const [pattern, plain] of PLAIN_WORDS) message = message.replace(pattern, plain);
  return where ? `${where}: ${message}` : message;
}

/** The X-Weed-Dropped header (a JSON list, or plain text) as a list of readable strings. */
export function droppedList(header) {
  if (!header) return [];
  let value;
  try {
    value = JSON.parse(header);
  } catch {
    return [header];
  }
  const items = Array.isArray(value) ? value : [value];
  return items.map((d) => (typeof d === "string" ? d : d && typeof d === "object" ? describeProblem(d) : String(d)));
}
