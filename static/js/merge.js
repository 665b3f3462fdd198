// Three-way merge of missions for a refused save (412): what the other side changed since the
// revision this tab started from is taken, what this tab changed is kept, and only a field both
// changed differently is a conflict for the user to decide. Lists of items with ids (routes,
// obstacles, no-go areas, world items) merge item by item; other lists (waypoints) are values.

/** Deep equality of plain JSON values. */
export function same(a, b) {
  if (a === b) return true;
  if (typeof a !== typeof b || a === null || b === null || typeof a !== "object") return false;
  if (Array.isArray(a) !== Array.isArray(b)) return false;
  if (Array.isArray(a)) return a.length === b.length && a.every((x, i) => same(x, b[i]));
  const ka = Object.keys(a).filter((k) => a[k] !== undefined);
  const kb = Object.keys(b).filter((k) => b[k] !== undefined);
  return ka.length === kb.length && ka.every((k) => same(a[k], b[k]));
}

const isObject = (v) => v !== null && typeof v === "object" && !Array.isArray(v);
const byId = (list) => Array.isArray(list) && list.every((x) => isObject(x) && typeof x.id === "string") && new Set(list.map((x) => x.id)).size === list.length;

/**
 * The changes from a to b as [{path, value}] (value undefined: deleted). Lists of items with
 * ids are compared item by item ("routes[primary].name"); other values as a whole.
 */
export function changes(a, b, path = "", out = []) {
  if (same(a, b)) return out;
  if (isObject(a) && isObject(b)) {
    for (const key of new Set([...Object.keys(a), ...Object.keys(b)])) changes(a[key], b[key], path ? `${path}.${key}` : key, out);
  } else if (byId(a) && byId(b)) {
    const before = new Map(a.map((x) => [x.id, x]));
    const after = new Map(b.map((x) => [x.id, x]));
    for (const id of new Set([...before.keys(), ...after.keys()])) changes(before.get(id), after.get(id), `${path}[${id}]`, out);
  } else {
    out.push({ path, value: b });
  }
  return out;
}

const overlaps = (p, q) => p === q || p.startsWith(`${q}.`) || p.startsWith(`${q}[`) || q.startsWith(`${p}.`) || q.startsWith(`${p}[`);

/**
 * Merge a refused save. Their changes are read between two copies in the server's form (the
 * revision this tab started from and the newest one), this tab's between two copies in the
 * editor's form, so defaults the server fills in are never mistaken for edits. Their changes
 * that touch nothing this tab changed are applied to mine; the rest are conflicts
 * {path, mine, theirs} (merged keeps mine there). Returns {merged, conflicts, taken}.
 */
export function mergeMissions({ baseServer, theirs, baseLocal, mine }) {
  const theirChanges = changes(baseServer, theirs);
  const myChanges = changes(baseLocal, mine);
  let merged = mine;
  const conflicts = [];
  const taken = [];
  for (const change of theirChanges) {
    const clash = myChanges.some((c) => overlaps(c.path, change.path));
    if (!clash) {
      merged = setAt(merged, change.path, change.value);
      taken.push(change.path);
    } else if (!same(getAt(mine, change.path), change.value)) {
      conflicts.push({ path: change.path, mine: getAt(mine, change.path), theirs: change.value });
    }
  }
  return { merged, conflicts, taken };
}

/** Take their value at each conflict the user gave to them: choose(conflict) -> "mine" | "theirs". */
export function resolveMerge(result, choose) {
  return result.conflicts.reduce((m, c) => (choose(c) === "theirs" ? setAt(m, c.path, c.theirs) : m), result.merged);
}

function getAt(obj, path) {
  const [head, rest] = splitPath(path);
  if (head === null) return obj;
  const next = Array.isArray(obj) ? obj.find((x) => x.id === head) : obj?.[head];
  return next === undefined ? undefined : getAt(next, rest);
}

/** Set a value at a merge path ("settings.time_budget_s", "routes[Primary].waypoints"). */
function setAt(obj, path, value) {
  const [head, rest] = splitPath(path);
  if (head === null) return value;
  if (Array.isArray(obj)) {
    const index = obj.findIndex((x) => x.id === head);
    if (index < 0) return value === undefined ? obj : [...obj, value];
    const next = setAt(obj[index], rest, value);
    const copy = [...obj];
    if (next === undefined) copy.splice(index, 1);
    else copy[index] = next;
    return copy;
  }
  const next = setAt(obj?.[head], rest, value);
  const copy = { ...obj };
  if (next === undefined) delete copy[head];
  else copy[head] = next;
  return copy;
}

function splitPath(path) {
  if (!path) return [null, ""];
  if (path.startsWith("[")) {
    const end = path.indexOf("]");
    return [path.slice(1, end), path.slice(end + 1).replace(/^\./, "")];
  }
  const m = /^([^.[]+)(.*)$/.exec(path);
  return [m[1], m[2].replace(/^\./, "")];
}

/** A short text of a value for the diff table. */
export function preview(value) {
  if (value === undefined) return "(deleted)";
  if (Array.isArray(value)) return `${value.length} item${value.length === 1 ? "" : "s"}`;
  const text = typeof value === "string" ? value : JSON.stringify(value);
  return text.length > 80 ? `${text.slice(0, 77)}…` : text;
}
