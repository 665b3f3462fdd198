"""The server's vehicle links: each a :class:`~weed_core.link.session.LinkSession` and a run.

Every link session is recorded as one of our MCAP run logs (source ``mavlink-link``), with a
row in the runs table from its start: the log is written while the link is open and the run
becomes ``completed`` when the link is closed (``DELETE /api/links/{id}``) or the service stops,
so it replays and compares like a simulated run. Link I/O runs in each session's own thread;
the routes wait for its answers with ``asyncio`` (never blocking the event loop).
"""

from __future__ import annotations

import logging
import threading
from dataclasses import dataclass
from typing import Any, Final

from app.settings import Settings
from app.store import MissionRow, Store, new_id
from weed_core.link.session import LinkSession
from weed_core.link.telemetry import TelemetryLog

MAX_LINKS: Final = 8
log = logging.getLogger("weed.links")


@dataclass
class Link:
    """One link: its id, session and the run that records it."""

    id: str
    session: LinkSession
    run_id: str


class LinkRegistry:
    """The open links (at most :data:`MAX_LINKS`)."""

    def __init__(self, store: Store, settings: Settings) -> None:
        self.store = store
        self.settings = settings
        self.links: dict[str, Link] = {}
        self.lock = threading.Lock()

    def open(self, endpoint: str, mission: MissionRow | None = None) -> Link:
        """Open a link to ``endpoint`` (LinkError for a bad one; ValueError when full).

        ``mission``: the plan the session is recorded against (its run is one of that
        mission's runs, and the log carries the plan and its origin, so it compares like a
        simulated run); without one the log's origin is where the vehicle was first seen.
        """
        from weed_core.runlog import McapRecorder

        with self.lock:
            if len(self.links) >= MAX_LINKS:
                raise ValueError(f"{MAX_LINKS} links are open; close one first")
            ident = new_id()
            run = self.store.create_run(
                mission.id if mission else None,
                mission.revision if mission else None,
                None,
                status="running",
                source="mavlink-link",
                name=f"link {endpoint}",
            )
            path = self.settings.runs_dir / f"{run['id']}.mcap"
            path.parent.mkdir(parents=True, exist_ok=True)
            plan = mission.body if mission else None
            try:
                session = LinkSession(endpoint, TelemetryLog(McapRecorder(path), plan))
            except Exception:
                self.store.delete_run(run["id"])
                raise
            link = Link(ident, session, run["id"])
            self.links[ident] = link
        log.info("link %s opened to %s (run %s)", ident, endpoint, run["id"])
        return link

    def get(self, ident: str) -> Link | None:
        """Return the link with this id, if open."""
        return self.links.get(ident)

    def close(self, ident: str) -> Link | None:
        """Close one link and finish its run (blocking: call it in a thread)."""
        with self.lock:
            link = self.links.pop(ident, None)
        if link is None:
            return None
        session = link.session
        summary: dict[str, Any] = {
            "status": "completed",
            "reason": "link closed",
            "endpoint": session.endpoint,
            "vehicle": session.vehicle.as_dict() if session.vehicle else None,
            "events": session.event_count,
        }
        session.close(summary)
        path = self.settings.runs_dir / f"{link.run_id}.mcap"
        if session.log is not None and session.log.started:
            self.store.finish_run_if_active(link.run_id, "completed", summary=summary)
        else:  # no position ever came: nothing to replay
            self.store.finish_run_if_active(
                link.run_id, "failed", error="the vehicle sent no position", summary=summary
            )
            path.unlink(missing_ok=True)
        log.info("link %s closed", ident)
        return link

    def close_all(self) -> None:
        """Close every link (at shutdown)."""
        for ident in list(self.links):
            self.close(ident)
