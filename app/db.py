"""SQLite plumbing shared by the store: the schema, one connection per thread, transactions.

Each thread gets its own connection (FastAPI runs sync endpoints in a thread pool; WAL lets
readers proceed while one writer commits). Writes that read-then-write (a save checking the
revision) run in ``BEGIN IMMEDIATE`` transactions so two saves cannot both win.
"""

from __future__ import annotations

import sqlite3
import threading
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from datetime import UTC, datetime
from pathlib import Path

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


def _owner_only(path: Path) -> None:
    """Make the database and its WAL files readable by their owner alone (0600).

    New files are made so by ``weed serve``'s umask; this also tightens a database an older
    version left 0644, which any local user could read.
    """
    for p in (path, path.with_name(path.name + "-wal"), path.with_name(path.name + "-shm")):
        try:
            if p.stat().st_mode & 0o077:
                p.chmod(0o600)
        except FileNotFoundError:
            pass


class Database:
    """One SQLite file in WAL mode, with the schema applied."""

    def __init__(self, path: Path) -> None:
        self.path = path
        path.parent.mkdir(mode=0o700, parents=True, exist_ok=True)
        self._local = threading.local()
        # executescript manages its own transaction.
        self._conn().executescript(SCHEMA)
        _owner_only(path)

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

    def close(self) -> None:
        """Close this thread's connection."""
        conn: sqlite3.Connection | None = getattr(self._local, "conn", None)
        if conn is not None:
            conn.close()
            self._local.conn = None
