// Pure edits of a mission: each takes a mission and returns a new one, copying only the path
// to what changed. Nothing here touches the DOM or the map.

/** The groups of map items, by path in the mission. */
export const ITEM_GROUPS = {
  obstacles: { label: "Obstacle", prefix: "obs" },
  nogo: { label: "No-go area", prefix: "nogo" },
  interest_areas: { label: "Interest area", prefix: "interest" },
  "world.obstacles": { label: "Unknown obstacle (world)", prefix: "wobs" },
  "world.hazards": { label: "Hazard (world)", prefix: "haz" },
  "world.targets": { label: "Target (world)", prefix: "tgt" },
};

/** A new empty mission around origin. */
export function newMission(origin, name = "untitled") {
  return {
    format: "weed-mission",
    version: 1,
    name,
    description: "",
    origin: { lat: origin.lat, lon: origin.lon },
    routes: [],
    obstacles: [],
    nogo: [],
    interest_areas: [],
    geofence: null,
    world: { obstacles: [], hazards: [], targets: [] },
    settings: { time_budget_s: 3600 },
  };
}

/** Fill in the lists a mission file may omit, so the editor can rely on them. */
export function normalise(mission) {
  const world = mission.world || {};
  return {
    ...mission,
    routes: mission.routes || [],
    obstacles: mission.obstacles || [],
    nogo: mission.nogo || [],
    interest_areas: mission.interest_areas || [],
    geofence: mission.geofence || null,
    world: { obstacles: world.obstacles || [], hazards: world.hazards || [], targets: world.targets || [] },
    settings: mission.settings || {},
  };
}

/** The mission as the server accepts it: routes need a waypoint, so empty routes are left out. */
export function forServer(mission) {
  const out = { ...mission, routes: mission.routes.filter((r) => r.waypoints.length > 0) };
  if (!out.geofence) delete out.geofence;
  return out;
}

export function getGroup(mission, group) {
  return group.startsWith("world.") ? mission.world[group.slice(6)] : mission[group];
}

function setGroup(mission, group, items) {
  if (group.startsWith("world.")) {
    return { ...mission, world: { ...mission.world, [group.slice(6)]: items } };
  }
  return { ...mission, [group]: items };
}

/** Every id in use in the mission. */
export function usedIds(mission) {
  const ids = new Set(mission.routes.map((r) => r.id));
  for (const group of Object.keys(ITEM_GROUPS)) for (const item of getGroup(mission, group)) ids.add(item.id);
  return ids;
}

/** A fresh id "<prefix>-<n>" not used in mission. */
export function freshId(mission, prefix) {
  const ids = usedIds(mission);
  let n = 1;
  while (ids.has(`${prefix}-${n}`)) n++;
  return `${prefix}-${n}`;
}

function replaceAt(list, index, value) {
  const out = list.slice();
  out[index] = value;
  return out;
}

function updateRoute(mission, r, fn) {
  const route = mission.routes[r];
  const next = fn(route);
  if (next === route) return mission;
  return { ...mission, routes: replaceAt(mission.routes, r, next) };
}

// --- routes -------------------------------------------------------------------------------

export function addRoute(mission, name) {
  const id = freshId(mission, mission.routes.length === 0 ? "primary" : "backup");
  const route = { id, name: name || (mission.routes.length === 0 ? "Primary" : `Backup ${mission.routes.length}`), speed: "conservative", waypoints: [] };
  return { ...mission, routes: [...mission.routes, route] };
}

export function removeRoute(mission, r) {
  return { ...mission, routes: mission.routes.filter((_, i) => i !== r) };
}

/** Move route r to position to (0 makes it the primary). */
export function moveRoute(mission, r, to) {
  if (to < 0 || to >= mission.routes.length || to === r) return mission;
  const routes = mission.routes.slice();
  const [route] = routes.splice(r, 1);
  routes.splice(to, 0, route);
  return { ...mission, routes };
}

export function patchRoute(mission, r, patch) {
  return updateRoute(mission, r, (route) => ({ ...route, ...patch }));
}

// --- waypoints ----------------------------------------------------------------------------

/** Insert waypoint wp into route r before index i (i = length appends). */
export function insertWaypoint(mission, r, i, wp) {
  return updateRoute(mission, r, (route) => {
    const waypoints = route.waypoints.slice();
    waypoints.splice(i, 0, wp);
    return { ...route, waypoints };
  });
}

export function moveWaypoint(mission, r, i, lat, lon) {
  return updateRoute(mission, r, (route) => {
    const wp = route.waypoints[i];
    if (wp.lat === lat && wp.lon === lon) return route;
    return { ...route, waypoints: replaceAt(route.waypoints, i, { ...wp, lat, lon }) };
  });
}

/** Merge patch into waypoint i of route r; keys set to undefined are removed. */
export function patchWaypoint(mission, r, i, patch) {
  return updateRoute(mission, r, (route) => {
    const wp = { ...route.waypoints[i], ...patch };
    for (const key of Object.keys(patch)) if (patch[key] === undefined) delete wp[key];
    return { ...route, waypoints: replaceAt(route.waypoints, i, wp) };
  });
}

export function deleteWaypoint(mission, r, i) {
  return updateRoute(mission, r, (route) => ({
    ...route,
    waypoints: route.waypoints.filter((_, k) => k !== i),
  }));
}

/** Move the waypoints at indices of route r by (dLat, dLon) degrees together: one edit. */
export function moveWaypoints(mission, r, indices, dLat, dLon) {
  if (!indices.length || (dLat === 0 && dLon === 0)) return mission;
  const moving = new Set(indices);
  return updateRoute(mission, r, (route) => ({
    ...route,
    waypoints: route.waypoints.map((wp, i) => (moving.has(i) ? { ...wp, lat: wp.lat + dLat, lon: wp.lon + dLon } : wp)),
  }));
}

/** Delete the waypoints at indices of route r together: one edit. */
export function deleteWaypoints(mission, r, indices) {
  const gone = new Set(indices);
  const route = mission.routes[r];
  if (!route || !route.waypoints.some((_, i) => gone.has(i))) return mission;
  return updateRoute(mission, r, (rt) => ({ ...rt, waypoints: rt.waypoints.filter((_, i) => !gone.has(i)) }));
}

/** Move waypoint from index `from` to index `to` within route r. */
export function reorderWaypoint(mission, r, from, to) {
  return updateRoute(mission, r, (route) => {
    if (to < 0 || to >= route.waypoints.length || to === from) return route;
    const waypoints = route.waypoints.slice();
    const [wp] = waypoints.splice(from, 1);
    waypoints.splice(to, 0, wp);
    return { ...route, waypoints };
  });
}

// --- obstacles, no-go areas, world items, geofence ----------------------------------------

export function addItem(mission, group, item) {
  const id = item.id || freshId(mission, ITEM_GROUPS[group].prefix);
  return setGroup(mission, group, [...getGroup(mission, group), { ...item, id }]);
}

export function patchItem(mission, group, id, patch) {
  const items = getGroup(mission, group);
  const index = items.findIndex((it) => it.id === id);
  if (index < 0) return mission;
  const item = { ...items[index], ...patch };
  for (const key of Object.keys(patch)) if (patch[key] === undefined) delete item[key];
  return setGroup(mission, group, replaceAt(items, index, item));
}

export function deleteItem(mission, group, id) {
  return setGroup(mission, group, getGroup(mission, group).filter((it) => it.id !== id));
}

export function setGeofence(mission, points) {
  return { ...mission, geofence: points ? { points } : null };
}

/** Merge patch into the survey (the planner's task); a null survey starts from the defaults. */
export function patchSurvey(mission, patch) {
  return { ...mission, survey: { ...(mission.survey || {}), ...patch } };
}

export function patchMission(mission, patch) {
  return { ...mission, ...patch };
}

export function patchSettings(mission, patch) {
  return { ...mission, settings: { ...mission.settings, ...patch } };
}
