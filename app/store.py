"""The embedded store: SQLite (WAL) in the data folder, missions with every revision, and runs.

Each thread gets its own connection (FastAPI runs sync endpoints in a thread pool; WAL lets
readers proceed while one writer commits). Writes that read-then-write (a save checking the
revision) run in ``BEGIN IMMEDIATE`` transactions so two saves cannot both win.
"""

from __future__ import annotations

import json
import sqlite3
import threading
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

SCHEMA = """
CREATE TABLE IF NOT EXISTS missions (
    id TEXT PRIMARY KEY,
    name TEXT NOT NULL,
    revision INTEGER NOT NULL,
    created_at TEXT NOT NULL,
    updated_at TEXT NOT NULL,
    route_count INTEGER NOT NULL,
    waypoint_count INTEGER NOT NULL,
    source TEXT NOT NULL DEFAULT ''
);
CREATE TABLE IF NOT EXISTS revisions (
    mission_id TEXT NOT NULL REFERENCES missions(id) ON DELETE CASCADE,
    revision INTEGER NOT NULL,
    saved_at TEXT NOT NULL,
    name TEXT NOT NULL,
    body TEXT NOT NULL,
    PRIMARY KEY (mission_id, revision)
);
CREATE TABLE IF NOT EXISTS runs (
    id TEXT PRIMARY KEY,
    mission_id TEXT,
    mission_revision INTEGER,
    seed INTEGER,
    status TEXT NOT NULL,
    progress REAL NOT NULL DEFAULT 0,
    sim_time_s REAL NOT NULL DEFAULT 0,
    created_at TEXT NOT NULL,
    started_at TEXT,
    finished_at TEXT,
    summary TEXT,
    error TEXT,
    source TEXT NOT NULL DEFAULT 'weed-simulator',
    name TEXT NOT NULL DEFAULT ''
);
CREATE INDEX IF NOT EXISTS runs_by_mission ON runs(mission_id, created_at);
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
"""

ACTIVE_STATUSES = ("queued", "running")
FINAL_STATUSES = ("completed", "failed", "cancelled", "interrupted", "imported")


def now_iso() -> str:
    """Now as ISO 8601 UTC with millisecond precision."""
    return datetime.now(UTC).isoformat(timespec="milliseconds").replace("+00:00", "Z")


def new_id() -> str:
    """A fresh opaque id (hex, safe in paths and URLs)."""
    return uuid.uuid4().hex[:16]


class StaleRevisionError(Exception):
    """A write named a revision that is no longer the current one."""

    def __init__(self, current: int) -> None:
        super().__init__(f"current revision is {current}")
        self.current = current


class NotFoundError(Exception):
    """No such mission, revision or run."""


@dataclass(frozen=True)
class MissionRow:
    """A mission's current state."""

    id: str
    name: str
    revision: int
    created_at: str
    updated_at: str
    route_count: int
    waypoint_count: int
    body: dict[str, Any]


def _counts(body: dict[str, Any]) -> tuple[str, int, int]:
    routes = body.get("routes", [])
    return (
        str(body.get("name", "")),
        len(routes),
        sum(len(r.get("waypoints", [])) for r in routes),
    )


class Store:
    """Missions, revisions and runs in one SQLite file."""

    def __init__(self, path: Path) -> None:
        self.path = path
        path.parent.mkdir(parents=True, exist_ok=True)
        self._local = threading.local()
        self._generation = 0
        self._gen_lock = threading.Lock()
        # executescript manages its own transaction.
        self._conn().executescript(SCHEMA)

    @property
    def generation(self) -> int:
        """Counts mission writes by this process (keys the cached mission list)."""
        return self._generation

    def _bump(self) -> None:
        with self._gen_lock:
            self._generation += 1

    # --- connections ------------------------------------------------------------------------

    def _conn(self) -> sqlite3.Connection:
        conn: sqlite3.Connection | None = getattr(self._local, "conn", None)
        if conn is None:
            conn = sqlite3.connect(self.path, timeout=30.0, isolation_level=None)
            conn.row_factory = sqlite3.Row
            conn.execute("PRAGMA journal_mode=WAL")
            conn.execute("PRAGMA synchronous=NORMAL")
            conn.execute("PRAGMA foreign_keys=ON")
            self._local.conn = conn
        return conn

    @contextmanager
    def _tx(self) -> Iterator[sqlite3.Connection]:
        """A write transaction that takes the write lock up front (no upgrade deadlocks)."""
        db = self._conn()
        db.execute("BEGIN IMMEDIATE")
        try:
            yield db
        except BaseException:
            db.execute("ROLLBACK")
            raise
        db.execute("COMMIT")

    # --- missions ---------------------------------------------------------------------------

    def create_mission(
        self,
        body: dict[str, Any],
        source: str = "",
        ident: str | None = None,
        replace_id: bool = False,
    ) -> MissionRow:
        """Store a new mission as revision 1 (``ident`` taken if free; else a fresh id)."""
        ts = now_iso()
        name, routes, waypoints = _counts(body)
        text = json.dumps(body, separators=(",", ":"))
        with self._tx() as db:
            taken = ident is not None and (
                db.execute("SELECT 1 FROM missions WHERE id = ?", (ident,)).fetchone() is not None
            )
            if ident is None or (taken and replace_id):
                ident = new_id()
            elif taken:
                raise ValueError(f"mission id {ident!r} is taken")
            db.execute(
                "INSERT INTO missions VALUES (?, ?, 1, ?, ?, ?, ?, ?)",
                (ident, name, ts, ts, routes, waypoints, source),
            )
            db.execute("INSERT INTO revisions VALUES (?, 1, ?, ?, ?)", (ident, ts, name, text))
        self._bump()
        return MissionRow(ident, name, 1, ts, ts, routes, waypoints, body)

    def list_missions(self) -> list[dict[str, Any]]:
        """Every mission, most recently updated first (no bodies)."""
        rows = self._conn().execute(
            "SELECT id, name, revision, updated_at, route_count, waypoint_count FROM missions"
            " ORDER BY updated_at DESC, id"
        )
        return [dict(r) for r in rows]

    def get_mission(self, ident: str) -> MissionRow:
        """The current revision of a mission."""
        row = (
            self._conn()
            .execute(
                "SELECT m.*, r.body FROM missions m JOIN revisions r"
                " ON r.mission_id = m.id AND r.revision = m.revision WHERE m.id = ?",
                (ident,),
            )
            .fetchone()
        )
        if row is None:
            raise NotFoundError(ident)
        return MissionRow(
            row["id"],
            row["name"],
            row["revision"],
            row["created_at"],
            row["updated_at"],
            row["route_count"],
            row["waypoint_count"],
            json.loads(row["body"]),
        )

    def current_revision(self, ident: str) -> int:
        """The mission's current revision number."""
        row = (
            self._conn().execute("SELECT revision FROM missions WHERE id = ?", (ident,)).fetchone()
        )
        if row is None:
            raise NotFoundError(ident)
        return int(row[0])

    def save_mission(self, ident: str, expected: int, body: dict[str, Any]) -> MissionRow:
        """Save a new revision if the current one is ``expected``; else StaleRevisionError."""
        ts = now_iso()
        name, routes, waypoints = _counts(body)
        text = json.dumps(body, separators=(",", ":"))
        with self._tx() as db:
            row = db.execute(
                "SELECT revision, created_at FROM missions WHERE id = ?", (ident,)
            ).fetchone()
            if row is None:
                raise NotFoundError(ident)
            if row["revision"] != expected:
                raise StaleRevisionError(row["revision"])
            rev = expected + 1
            db.execute("INSERT INTO revisions VALUES (?, ?, ?, ?, ?)", (ident, rev, ts, name, text))
            db.execute(
                "UPDATE missions SET name=?, revision=?, updated_at=?, route_count=?,"
                " waypoint_count=? WHERE id=?",
                (name, rev, ts, routes, waypoints, ident),
            )
        self._bump()
        return MissionRow(ident, name, rev, row["created_at"], ts, routes, waypoints, body)

    def delete_mission(self, ident: str, expected: int | None = None) -> list[str]:
        """Delete a mission, its revisions and its runs; return the deleted run ids."""
        with self._tx() as db:
            row = db.execute("SELECT revision FROM missions WHERE id = ?", (ident,)).fetchone()
            if row is None:
                raise NotFoundError(ident)
            if expected is not None and row["revision"] != expected:
                raise StaleRevisionError(row["revision"])
            runs = [r[0] for r in db.execute("SELECT id FROM runs WHERE mission_id = ?", (ident,))]
            db.execute("DELETE FROM runs WHERE mission_id = ?", (ident,))
            db.execute("DELETE FROM revisions WHERE mission_id = ?", (ident,))
            db.execute("DELETE FROM missions WHERE id = ?", (ident,))
        self._bump()
        return runs

    def list_revisions(self, ident: str) -> list[dict[str, Any]]:
        """Every saved revision of a mission, newest first."""
        self.current_revision(ident)
        rows = self._conn().execute(
            "SELECT revision, saved_at, name FROM revisions WHERE mission_id = ?"
            " ORDER BY revision DESC",
            (ident,),
        )
        return [dict(r) for r in rows]

    def get_revision(self, ident: str, revision: int) -> dict[str, Any]:
        """The mission JSON of one revision."""
        row = (
            self._conn()
            .execute(
                "SELECT body FROM revisions WHERE mission_id = ? AND revision = ?",
                (ident, revision),
            )
            .fetchone()
        )
        if row is None:
            raise NotFoundError(f"{ident} revision {revision}")
        body: dict[str, Any] = json.loads(row[0])
        return body

    # --- meta -------------------------------------------------------------------------------

    def get_meta(self, key: str) -> str | None:
        """A stored setting of the store itself."""
        row = self._conn().execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
        return None if row is None else str(row[0])

    def set_meta(self, key: str, value: str) -> None:
        """Store a setting of the store itself."""
        with self._tx() as db:
            db.execute("INSERT OR REPLACE INTO meta VALUES (?, ?)", (key, value))

    # --- runs -------------------------------------------------------------------------------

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

    def count_runs(self, status: str) -> int:
        """How many runs have this status."""
        row = self._conn().execute("SELECT COUNT(*) FROM runs WHERE status = ?", (status,))
        return int(row.fetchone()[0])

    def delete_run(self, ident: str) -> None:
        """Remove a run row."""
        with self._tx() as db:
            db.execute("DELETE FROM runs WHERE id = ?", (ident,))

    def close(self) -> None:
        """Close this thread's connection."""
        conn: sqlite3.Connection | None = getattr(self._local, "conn", None)
        if conn is not None:
            conn.close()
            self._local.conn = None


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
        fields = {**fields, "summary": json.dumps(fields["summary"], separators=(",", ":"))}
    cols = ", ".join(f"{k} = ?" for k in fields)
    db.execute(f"UPDATE runs SET {cols} WHERE id = ?", (*fields.values(), ident))


def _run_dict(row: sqlite3.Row) -> dict[str, Any]:
    d = dict(row)
    d["summary"] = json.loads(d["summary"]) if d["summary"] else None
    return d
