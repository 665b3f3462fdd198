// The mission under edit as a history of immutable snapshots: every edit returns a new mission
// that shares unchanged parts with the old one, so undo/redo is a pointer move and renderers can
// find what changed by identity (===) instead of deep comparison.

const MAX_HISTORY = 300;

export class MissionHistory {
  constructor() {
    this._past = [];
    this._future = [];
    this._current = null;
    this._saved = null;
    this._listeners = new Set();
  }

  /** The current mission snapshot (treat as read-only). */
  get mission() {
    return this._current;
  }

  get canUndo() {
    return this._past.length > 0;
  }

  get canRedo() {
    return this._future.length > 0;
  }

  /** True when the current snapshot differs from the last one loaded or saved. */
  get dirty() {
    return this._current !== this._saved;
  }

  /** Label of the edit that undo would revert. */
  get undoLabel() {
    return this._past.at(-1)?.label ?? "";
  }

  get redoLabel() {
    return this._future.at(-1)?.label ?? "";
  }

  /** Call fn(mission, previous, reason) after every change; returns an unsubscribe function. */
  subscribe(fn) {
    this._listeners.add(fn);
    return () => this._listeners.delete(fn);
  }

  /** Start over with mission as the saved state; clears undo and redo. */
  reset(mission) {
    const previous = this._current;
    this._past = [];
    this._future = [];
    this._current = mission;
    this._saved = mission;
    this._emit(previous, "reset");
  }

  /** The snapshot last loaded or saved (the base of a merge). */
  get saved() {
    return this._saved;
  }

  /** Make mission the saved state without touching the current one (after a merge). */
  rebase(mission) {
    this._saved = mission;
  }

  /** Mark the current snapshot as saved (after a successful PUT). */
  markSaved(mission = this._current) {
    if (mission !== this._current) {
      // The server may normalise the mission; adopt its copy without an undo step.
      const previous = this._current;
      this._current = mission;
      this._saved = mission;
      this._emit(previous, "saved");
      return;
    }
    this._saved = mission;
    this._emit(this._current, "saved");
  }

  /** Apply edit(mission) -> new mission as one undo step named label; no-op if unchanged. */
  apply(edit, label) {
    const previous = this._current;
    const next = edit(previous);
    if (next === previous || next === undefined) return false;
    this._past.push({ mission: previous, label });
    if (this._past.length > MAX_HISTORY) this._past.shift();
    this._future = [];
    this._current = next;
    this._emit(previous, label);
    return true;
  }

  undo() {
    const entry = this._past.pop();
    if (!entry) return false;
    const previous = this._current;
    this._future.push({ mission: previous, label: entry.label });
    this._current = entry.mission;
    this._emit(previous, `undo ${entry.label}`);
    return true;
  }

  redo() {
    const entry = this._future.pop();
    if (!entry) return false;
    const previous = this._current;
    this._past.push({ mission: previous, label: entry.label });
    this._current = entry.mission;
    this._emit(previous, `redo ${entry.label}`);
    return true;
  }

  _emit(previous, reason) {
    for (const fn of this._listeners) fn(this._current, previous, reason);
  }
}
