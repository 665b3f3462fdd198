"""The embedded store: SQLite (WAL) in the data folder, missions with every revision, and runs.

Missions live here; runs in :mod:`app.store_runs`, the SQLite plumbing in :mod:`app.db`.
"""

from __future__ import annotations

import dataclasses
import json
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from app.db import NotFoundError, StaleRevisionError, new_id, now_iso
from app.store_campaigns import CampaignStore
from app.store_plans import PlanStore
from app.store_runs import ACTIVE_STATUSES, FINAL_STATUSES, RunStore

__all__ = [
    "ACTIVE_STATUSES",
    "FINAL_STATUSES",
    "MissionRow",
    "NotFoundError",
    "StaleRevisionError",
    "Store",
    "new_id",
    "now_iso",
]


SQLITE_INT_MAX = 2**63 - 1  # larger Python ints raise OverflowError when bound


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


def mission_counts(body: dict[str, Any]) -> tuple[str, int, int]:
    """A mission's name, route count and waypoint count, as the mission list shows them."""
    routes = body.get("routes", [])
    return (
        str(body.get("name", "")),
        len(routes),
        sum(len(r.get("waypoints", [])) for r in routes),
    )


class Store(RunStore, CampaignStore, PlanStore):
    """Missions, revisions, runs, campaigns, plans and the store's settings in one SQLite file."""

    def __init__(self, path: Path) -> None:
        super().__init__(path)
        self._generation = 0
        self._gen_lock = threading.Lock()

    @property
    def generation(self) -> int:
        """Counts mission writes by this process (keys the cached mission list)."""
        return self._generation

    def _bump(self) -> None:
        with self._gen_lock:
            self._generation += 1

    # --- missions ---------------------------------------------------------------------------

    def create_mission(
        self,
        body: dict[str, Any],
        source: str = "",
        ident: str | None = None,
        replace_id: bool = False,
    ) -> MissionRow:
        """Store a new mission as revision 1 (``ident`` taken if free; else a fresh id)."""
        row = self.create_mission_text(
            json.dumps(body, separators=(",", ":")), mission_counts(body), source, ident, replace_id
        )
        return dataclasses.replace(row, body=body)

    def create_mission_text(
        self,
        text: str,
        counts: tuple[str, int, int],
        source: str = "",
        ident: str | None = None,
        replace_id: bool = False,
    ) -> MissionRow:
        """Store mission JSON already serialized, with its (name, routes, waypoints).

        The row's ``body`` is left empty: the caller holds the mission (app.bodies).
        """
        ts = now_iso()
        name, routes, waypoints = counts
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
        return MissionRow(ident, name, 1, ts, ts, routes, waypoints, {})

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
        text = json.dumps(body, separators=(",", ":"))
        row = self.save_mission_text(ident, expected, text, mission_counts(body))
        return dataclasses.replace(row, body=body)

    def save_mission_text(
        self, ident: str, expected: int, text: str, counts: tuple[str, int, int]
    ) -> MissionRow:
        """:meth:`save_mission` of JSON already serialized; the row's ``body`` is empty."""
        ts = now_iso()
        name, routes, waypoints = counts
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
        return MissionRow(ident, name, rev, row["created_at"], ts, routes, waypoints, {})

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
            db.execute(
                "DELETE FROM campaign_runs WHERE campaign_id IN"
                " (SELECT id FROM campaigns WHERE mission_id = ?)",
                (ident,),
            )
            db.execute("DELETE FROM campaigns WHERE mission_id = ?", (ident,))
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
        if not 0 < revision <= SQLITE_INT_MAX:  # SQLite cannot bind it: no such revision
            raise NotFoundError(f"{ident} revision {revision}")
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
