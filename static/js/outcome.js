// A run's outcome as every view shows it. The job (queued, running, then ended) is not the
// mission: a simulation that ran to its end may have left the robot disabled on a bank. The
// API gives each run an `outcome` (weed_core/outcome.py): "completed", "failed/<reason>",
// "error", "cancelled", "interrupted", or null while it runs; a campaign's rows and its
// outcome counts use the same keys. This module is the one place that turns them into text.

/** A campaign row's outcome key from its status and reason (as RunRow.outcome). */
export function rowOutcome(row) {
  if (row.status === "failed") return row.reason ? `failed/${row.reason}` : "failed";
  return row.status;
}

/** An outcome as a person reads it: "failed/disabled" -> "failed: disabled". */
export function outcomeText(outcome) {
  if (!outcome) return "no outcome";
  const i = outcome.indexOf("/");
  return i < 0 ? outcome : `${outcome.slice(0, i)}: ${outcome.slice(i + 1)}`;
}

/** The CSS state of an outcome: st-completed (green), st-failed (red), or its own. */
export function outcomeClass(outcome) {
  if (outcome === "completed") return "st-completed";
  if (!outcome) return "st-none";
  if (outcome.startsWith("failed") || outcome === "error") return "st-failed";
  return `st-${outcome}`;
}

/** What a run list shows of a run: its job while it is active, else the mission's outcome. */
export function runStateText(run) {
  if (run.status === "queued" || run.status === "running") return run.status;
  if (run.outcome) return outcomeText(run.outcome);
  return run.status === "imported" ? "imported (no outcome in the log)" : run.status;
}

/** The CSS state class of a run in a list (its job's while active). */
export function runStateClass(run) {
  if (run.status === "queued" || run.status === "running") return `st-${run.status}`;
  return run.outcome ? outcomeClass(run.outcome) : `st-${run.status}`;
}
