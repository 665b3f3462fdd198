"""Campaigns in the store: the campaign, its spec and state, and one row per finished run.

Rows are written in batches as they stream in from the engine, so a campaign stopped by a crash
or a restart keeps every run that had finished (the campaign itself is then ``interrupted``).
A row keeps the core's ``RunRow.to_dict()`` as JSON, with the columns a query sorts or filters
on (index, seed, status, reason) beside it.
"""

from __future__ import annotations

import json
import sqlite3
from collections.abc import Iterable, Iterator
from typing import Any

from app.db import Database, NotFoundError, new_id, now_iso
from app.jsonsafe import json_safe

CAMPAIGN_SCHEMA = """
CREATE TABLE IF NOT EXISTS campaigns (
    id TEXT PRIMARY KEY,
    mission_id TEXT NOT NULL,
    mission_revision INTEGER NOT NULL,
    name TEXT NOT NULL DEFAULT '',
    status TEXT NOT NULL,
    runs INTEGER NOT NULL,
    seed INTEGER NOT NULL,
    vary TEXT NOT NULL,
    engine TEXT NOT NULL DEFAULT '',
    created_at TEXT NOT NULL,
    started_at TEXT,
    finished_at TEXT,
    wall_time_s REAL NOT NULL DEFAULT 0,
    summary TEXT,
    error TEXT
);
CREATE INDEX IF NOT EXISTS campaigns_by_mission ON campaigns(mission_id, created_at);
CREATE TABLE IF NOT EXISTS campaign_runs (
    campaign_id TEXT NOT NULL REFERENCES campaigns(id) ON DELETE CASCADE,
    idx INTEGER NOT NULL,
    seed INTEGER NOT NULL,
    status TEXT NOT NULL,
    reason TEXT,
    row TEXT NOT NULL,
    PRIMARY KEY (campaign_id, idx)
);
"""

CAMPAIGN_ACTIVE = ("queued", "running")
CAMPAIGN_FINAL = ("completed", "cancelled", "interrupted", "failed")
INTERRUPTED_MESSAGE = "the service stopped before the campaign finished"

_CAMPAIGN_COLUMNS = frozenset(
    {"status", "engine", "started_at", "finished_at", "wall_time_s", "summary", "error"}
)


class CampaignStore(Database):
    """The campaigns and campaign_runs tables."""

    def __init__(self, path: Any) -> None:
        super().__init__(path)
        self._conn().executescript(CAMPAIGN_SCHEMA)

    def create_campaign(
        self,
        mission_id: str,
        mission_revision: int,
        name: str,
        runs: int,
        seed: int,
        vary: list[str],
    ) -> dict[str, Any]:
        """Insert a queued campaign and return it."""
        ident = new_id()
        with self._tx() as db:
            db.execute(
                "INSERT INTO campaigns (id, mission_id, mission_revision, name, status, runs,"
                " seed, vary, created_at) VALUES (?, ?, ?, ?, 'queued', ?, ?, ?, ?)",
                (
                    ident,
                    mission_id,
                    mission_revision,
                    name,
                    runs,
                    seed,
                    json.dumps(vary),
                    now_iso(),
                ),
            )
        return self.get_campaign(ident)

    def get_campaign(self, ident: str) -> dict[str, Any]:
        """A campaign with its count of finished runs (``done``) and successes."""
        row = (
            self._conn()
            .execute(
                "SELECT c.*, (SELECT COUNT(*) FROM campaign_runs r WHERE r.campaign_id = c.id)"
                " AS done, (SELECT COUNT(*) FROM campaign_runs r WHERE r.campaign_id = c.id"
                " AND r.status = 'completed') AS succeeded FROM campaigns c WHERE c.id = ?",
                (ident,),
            )
            .fetchone()
        )
        if row is None:
            raise NotFoundError(ident)
        return _campaign_dict(row)

    def list_campaigns(self, mission_id: str) -> list[dict[str, Any]]:
        """A mission's campaigns, newest first."""
        rows = self._conn().execute(
            "SELECT c.*, (SELECT COUNT(*) FROM campaign_runs r WHERE r.campaign_id = c.id)"
            " AS done, (SELECT COUNT(*) FROM campaign_runs r WHERE r.campaign_id = c.id"
            " AND r.status = 'completed') AS succeeded FROM campaigns c"
            " WHERE c.mission_id = ? ORDER BY c.created_at DESC, c.id",
            (mission_id,),
        )
        return [_campaign_dict(r) for r in rows]

    def update_campaign(self, ident: str, **fields: Any) -> None:
        """Set some columns of a campaign (summary is stored as JSON)."""
        bad = set(fields) - _CAMPAIGN_COLUMNS
        if bad:
            raise ValueError(f"unknown campaign columns {sorted(bad)}")
        if fields.get("summary") is not None:
            fields["summary"] = json.dumps(
                json_safe(fields["summary"]), separators=(",", ":"), allow_nan=False
            )
        cols = ", ".join(f"{k} = ?" for k in fields)
        with self._tx() as db:
            db.execute(f"UPDATE campaigns SET {cols} WHERE id = ?", (*fields.values(), ident))

    def finish_campaign_if_active(self, ident: str, status: str, **fields: Any) -> bool:
        """Move a queued or running campaign to a final status; False if it had already ended."""
        row = self._conn().execute("SELECT status FROM campaigns WHERE id = ?", (ident,))
        found = row.fetchone()
        if found is None or found[0] not in CAMPAIGN_ACTIVE:
            return False
        self.update_campaign(ident, status=status, finished_at=now_iso(), **fields)
        return True

    def add_campaign_rows(self, ident: str, rows: Iterable[dict[str, Any]]) -> None:
        """Store finished runs (``RunRow.to_dict()`` form); a run stored twice keeps the last."""
        values = [
            (
                ident,
                int(r["index"]),
                int(r["seed"]),
                str(r["status"]),
                r.get("reason"),
                json.dumps(json_safe(r), separators=(",", ":"), allow_nan=False),
            )
            for r in rows
        ]
        if not values:
            return
        with self._tx() as db:
            db.executemany("INSERT OR REPLACE INTO campaign_runs VALUES (?, ?, ?, ?, ?, ?)", values)

    def iter_campaign_rows(self, ident: str, after: int | None = None) -> Iterator[dict[str, Any]]:
        """The campaign's stored runs, one at a time (bounded memory), each with its ``seq``.

        ``seq`` is the row's SQLite rowid, which grows with every insert (a run stored again
        gets a new one): rows come in index order, or with ``after`` only those stored after
        that ``seq``, in the order they were stored, so a poller can fetch what is new.
        """
        if after is None:
            cursor = self._conn().execute(
                "SELECT rowid, row FROM campaign_runs WHERE campaign_id = ? ORDER BY idx",
                (ident,),
            )
        else:
            cursor = self._conn().execute(
                "SELECT rowid, row FROM campaign_runs WHERE campaign_id = ? AND rowid > ?"
                " ORDER BY rowid",
                (ident, after),
            )
        for seq, text in cursor:
            row: dict[str, Any] = json.loads(text)
            row["seq"] = int(seq)
            yield row

    def delete_campaign(self, ident: str) -> bool:
        """Delete an ended campaign and its rows; False (nothing deleted) while it is active.

        NotFoundError when there is no such campaign. The check and the delete are one
        transaction, so a campaign cannot start running in between.
        """
        with self._tx() as db:
            found = db.execute("SELECT status FROM campaigns WHERE id = ?", (ident,)).fetchone()
            if found is None:
                raise NotFoundError(ident)
            if found[0] in CAMPAIGN_ACTIVE:
                return False
            db.execute("DELETE FROM campaign_runs WHERE campaign_id = ?", (ident,))
            db.execute("DELETE FROM campaigns WHERE id = ?", (ident,))
        return True

    def count_active_campaigns(self) -> int:
        """How many campaigns are queued or running."""
        cursor = self._conn().execute(
            "SELECT COUNT(*) FROM campaigns WHERE status IN ('queued', 'running')"
        )
        return int(cursor.fetchone()[0])

    def mark_campaigns_interrupted(self) -> list[str]:
        """Mark every queued or running campaign interrupted (at start-up); rows are kept."""
        with self._tx() as db:
            ids = [
                r[0]
                for r in db.execute(
                    "SELECT id FROM campaigns WHERE status IN ('queued', 'running')"
                )
            ]
            db.execute(
                "UPDATE campaigns SET status = 'interrupted', finished_at = ?, error = ?"
                " WHERE status IN ('queued', 'running')",
                (now_iso(), INTERRUPTED_MESSAGE),
            )
        return ids


def _campaign_dict(row: sqlite3.Row) -> dict[str, Any]:
    d = dict(row)
    d["vary"] = json.loads(d["vary"])
    d["summary"] = json.loads(d["summary"]) if d["summary"] else None
    return d
