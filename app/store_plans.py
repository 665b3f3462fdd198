"""Plans in the store: one row per planning job, its options, state and, once done, its result.

The result (the ``weed plan --json`` keys with each candidate's mission) is kept as one JSON
text: it is written once when the job ends and read whole by the poll and the accept. A plan
queued or running when the service stops is ``interrupted`` at the next start (nothing of a
half-made plan is worth keeping: planning again takes seconds).
"""

from __future__ import annotations

import json
from typing import Any

from app.db import Database, NotFoundError, new_id, now_iso
from app.jsonsafe import json_safe

PLAN_SCHEMA = """
CREATE TABLE IF NOT EXISTS plans (
    id TEXT PRIMARY KEY,
    mission_id TEXT NOT NULL REFERENCES missions(id) ON DELETE CASCADE,
    mission_revision INTEGER NOT NULL,
    status TEXT NOT NULL,
    options TEXT NOT NULL,
    progress REAL NOT NULL DEFAULT 0,
    message TEXT NOT NULL DEFAULT '',
    created_at TEXT NOT NULL,
    finished_at TEXT,
    result TEXT,
    error TEXT,
    problems TEXT,
    accepted_revision INTEGER
);
CREATE INDEX IF NOT EXISTS plans_by_mission ON plans(mission_id, created_at);
"""

PLAN_ACTIVE = ("queued", "running")
PLAN_FINAL = ("completed", "cancelled", "interrupted", "failed")
PLAN_INTERRUPTED_MESSAGE = "the service stopped before the plan was made; generate it again"

_JSON_COLUMNS = ("options", "result", "problems")
_PLAN_COLUMNS = frozenset(
    {"status", "progress", "message", "finished_at", "result", "error", "problems"}
    | {"accepted_revision"}
)


def _dumps(value: Any) -> str:
    return json.dumps(json_safe(value), separators=(",", ":"), allow_nan=False)


class PlanStore(Database):
    """The plans table."""

    def __init__(self, path: Any) -> None:
        super().__init__(path)
        self._conn().executescript(PLAN_SCHEMA)

    def create_plan(self, mission_id: str, revision: int, options: dict[str, Any]) -> str:
        """Insert a queued plan of the mission's ``revision`` and return its id."""
        ident = new_id()
        with self._tx() as db:
            db.execute(
                "INSERT INTO plans (id, mission_id, mission_revision, status, options, created_at)"
                " VALUES (?, ?, ?, 'queued', ?, ?)",
                (ident, mission_id, revision, _dumps(options), now_iso()),
            )
        return ident

    def get_plan(self, ident: str) -> dict[str, Any]:
        """The plan as a dict (JSON columns decoded); NotFoundError when there is none."""
        row = self._conn().execute("SELECT * FROM plans WHERE id = ?", (ident,)).fetchone()
        if row is None:
            raise NotFoundError(ident)
        out = dict(row)
        for key in _JSON_COLUMNS:
            if out[key] is not None:
                out[key] = json.loads(out[key])
        return out

    def update_plan(self, ident: str, **fields: Any) -> None:
        """Set some columns of a plan (result and problems are stored as JSON)."""
        bad = set(fields) - _PLAN_COLUMNS
        if bad:
            raise ValueError(f"unknown plan columns {sorted(bad)}")
        for key in ("result", "problems"):
            if fields.get(key) is not None:
                fields[key] = _dumps(fields[key])
        cols = ", ".join(f"{k} = ?" for k in fields)
        with self._tx() as db:
            db.execute(f"UPDATE plans SET {cols} WHERE id = ?", (*fields.values(), ident))

    def finish_plan_if_active(self, ident: str, status: str, **fields: Any) -> bool:
        """Move a queued or running plan to a final status; False if it had already ended."""
        found = self._conn().execute("SELECT status FROM plans WHERE id = ?", (ident,)).fetchone()
        if found is None or found[0] not in PLAN_ACTIVE:
            return False
        self.update_plan(ident, status=status, finished_at=now_iso(), **fields)
        return True

    def mark_plans_interrupted(self) -> int:
        """Mark every queued or running plan interrupted (at start-up); return how many."""
        with self._tx() as db:
            cursor = db.execute(
                "UPDATE plans SET status = 'interrupted', finished_at = ?, error = ?"
                " WHERE status IN ('queued', 'running')",
                (now_iso(), PLAN_INTERRUPTED_MESSAGE),
            )
        return int(cursor.rowcount)
