// The HTTP client of the plan routes (one function per endpoint), errors as api.js's ApiError.

import { call } from "./api.js";

const enc = encodeURIComponent;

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
