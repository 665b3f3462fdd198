"""Runs in the store: their status, progress, summary and history per mission."""

from __future__ import annotations

import json
import sqlite3
from typing import Any

from app.db import Database, NotFoundError, new_id, now_iso
from app.jsonsafe import json_safe
from weed_core.outcome import outcome_of

ACTIVE_STATUSES = ("queued", "running")
FINAL_STATUSES = ("completed", "failed", "cancelled", "interrupted", "imported")


class RunStore(Database):
    """The runs table."""

    def create_run(
        self,
        mission_id: str | None,
        mission_revision: int | None,
        seed: int | None,
        status: str = "queued",
        source: str = "weed-simulator",
        name: str = "",
        ident: str | None = None,
    ) -> dict[str, Any]:
        """Insert a run and return it."""
        ident = ident or new_id()
        with self._tx() as db:
            db.execute(
                "INSERT INTO runs (id, mission_id, mission_revision, seed, status, created_at,"
                " source, name) VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
                (ident, mission_id, mission_revision, seed, status, now_iso(), source, name),
            )
        return self.get_run(ident)

    def get_run(self, ident: str) -> dict[str, Any]:
        """A run as the API returns it."""
        row = self._conn().execute("SELECT * FROM runs WHERE id = ?", (ident,)).fetchone()
        if row is None:
            raise NotFoundError(ident)
        return _run_dict(row)

    def list_runs(self, mission_id: str) -> list[dict[str, Any]]:
        """A mission's runs, newest first."""
        rows = self._conn().execute(
            "SELECT * FROM runs WHERE mission_id = ? ORDER BY created_at DESC, id", (mission_id,)
        )
        return [_run_dict(r) for r in rows]

    def update_run(self, ident: str, **fields: Any) -> None:
        """Set some columns of a run (summary is stored as JSON)."""
        with self._tx() as db:
            _update_run(db, ident, fields)

    def finish_run_if_active(self, ident: str, status: str, **fields: Any) -> bool:
        """Move a queued or running run to a final status; False if it had already ended."""
        with self._tx() as db:
            row = db.execute("SELECT status FROM runs WHERE id = ?", (ident,)).fetchone()
            if row is None or row[0] not in ACTIVE_STATUSES:
                return False
            _update_run(db, ident, {"status": status, "finished_at": now_iso(), **fields})
        return True

    def mark_started(self, ident: str) -> None:
        """Queued -> running (a no-op when the run has already ended)."""
        with self._tx() as db:
            db.execute(
                "UPDATE runs SET status = 'running', started_at = ?"
                " WHERE id = ? AND status = 'queued'",
                (now_iso(), ident),
            )

    def set_progress(self, ident: str, progress: float, sim_time_s: float) -> None:
        """Record progress of an active run (ignored once it has ended)."""
        with self._tx() as db:
            db.execute(
                "UPDATE runs SET progress = ?, sim_time_s = ?"
                " WHERE id = ? AND status IN ('queued', 'running')",
                (progress, sim_time_s, ident),
            )

    def mark_interrupted(self) -> list[str]:
        """Mark every queued or running run as interrupted (called at start-up)."""
        with self._tx() as db:
            ids = [
                r[0]
                for r in db.execute("SELECT id FROM runs WHERE status IN ('queued', 'running')")
            ]
            db.execute(
                "UPDATE runs SET status = 'interrupted', finished_at = ?,"
                " error = 'the service stopped before the run finished'"
                " WHERE status IN ('queued', 'running')",
                (now_iso(),),
            )
        return ids

    def delete_run(self, ident: str) -> None:
        """Remove a run row."""
        with self._tx() as db:
            db.execute("DELETE FROM runs WHERE id = ?", (ident,))


_RUN_COLUMNS = frozenset(
    {
        "status",
        "progress",
        "sim_time_s",
        "started_at",
        "finished_at",
        "summary",
        "error",
        "mission_id",
        "mission_revision",
        "seed",
        "source",
        "name",
    }
)


def _update_run(db: sqlite3.Connection, ident: str, fields: dict[str, Any]) -> None:
    bad = set(fields) - _RUN_COLUMNS
    if bad:
        raise ValueError(f"unknown run columns {sorted(bad)}")
    if fields.get("summary") is not None:
        summary = json.dumps(json_safe(fields["summary"]), separators=(",", ":"), allow_nan=False)
        fields = {**fields, "summary": summary}
    cols = ", ".join(f"{k} = ?" for k in fields)
    db.execute(f"UPDATE runs SET {cols} WHERE id = ?", (*fields.values(), ident))


def _run_dict(row: sqlite3.Row) -> dict[str, Any]:
    d = dict(row)
    d["summary"] = json.loads(d["summary"]) if d["summary"] else None
    # ``status`` is the job's; ``outcome`` the mission's (weed_core.outcome), the one the UI shows.
    d["outcome"] = outcome_of(d["status"], d["summary"])
    return d
