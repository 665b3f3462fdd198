// The HTTP client of the plan routes (one function per endpoint), errors as api.js's ApiError.

import { ApiError } from "./api.js";

const enc = encodeURIComponent;

async function call(method, url, json, headers = {}) {
  const init = { method, headers: { ...headers } };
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
  return { payload, response };
}

export const planApi = {
  /** Start a plan of the mission's saved revision with weed plan's options -> {id, ...}. */
  start: async (missionId, options) => (await call("POST", `/api/missions/${enc(missionId)}/plans`, options)).payload,
  /** Status, progress and, once completed, the --json keys with each candidate's mission. */
  get: async (id) => (await call("GET", `/api/plans/${enc(id)}`)).payload,
  cancel: async (id) => (await call("POST", `/api/plans/${enc(id)}/cancel`)).payload,
  /** Save candidate `candidate` as the mission's next revision (If-Match: the revision edited). */
  async accept(id, candidate, etag) {
    const { payload, response } = await call("POST", `/api/plans/${enc(id)}/accept`, { candidate }, etag ? { "if-match": etag } : {});
    return { ...payload, etag: response.headers.get("etag") };
  },
};
