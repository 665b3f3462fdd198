"""Campaigns in the server: each runs in a thread of its own through the core's Engine.

The thread only hands the campaign to the engine (a local process pool, or Dask when
``WEED_DASK_SCHEDULER`` is set) and stores the rows it yields in batches, so the event loop
never waits on a simulation and a restart loses at most the last half second of rows. The
server keeps per campaign only counters (done, succeeded): rows live in SQLite, which is what
keeps a 1000-run campaign's memory flat.
"""

from __future__ import annotations

import logging
import sqlite3
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from app.settings import Settings
from app.store import Store, now_iso
from app.store_campaigns import INTERRUPTED_MESSAGE
from app.worker import WORKER_NICE
from weed_core.campaign import (
    CampaignSpec,
    Engine,
    RunRow,
    dask_engine,
    local_engine,
    parse_vary,
    run_campaign,
    summarize,
)
from weed_core.mission import Mission

log = logging.getLogger("weed.campaigns")

# Rows are written to SQLite at least this often (and every FLUSH_ROWS rows).
FLUSH_INTERVAL_S = 0.5
FLUSH_ROWS = 100
# A running campaign's summary so far is recomputed from its stored rows at most this often.
LIVE_SUMMARY_S = 2.0


class CampaignLimitError(Exception):
    """Too many campaigns are queued or running already."""


@dataclass
class LiveCampaign:
    """What the server knows of a running campaign beyond its stored rows."""

    runs: int
    cancel: threading.Event = field(default_factory=threading.Event)
    started: float = field(default_factory=time.monotonic)
    done: int = 0
    succeeded: int = 0
    stored: int = 0  # rows in SQLite: they are written in batches, a little after ``done``
    thread: threading.Thread | None = None
    summary: dict[str, Any] | None = None  # the summary so far, and when and at what count
    summary_at: float = 0.0
    summary_rows: int = 0

    def progress(self) -> dict[str, Any]:
        """Runs done, success so far and the estimated time left."""
        elapsed = time.monotonic() - self.started
        eta = elapsed / self.done * (self.runs - self.done) if self.done else None
        return {
            "done": self.done,
            "runs": self.runs,
            "fraction": self.done / self.runs if self.runs else 1.0,
            "succeeded": self.succeeded,
            "success_rate": self.succeeded / self.done if self.done else None,
            "elapsed_s": elapsed,
            "eta_s": eta,
        }


def spec_from(campaign: dict[str, Any]) -> CampaignSpec:
    """The core's spec of a stored campaign (ValueError when it is not a valid one)."""
    vary = tuple(parse_vary(text) for text in campaign["vary"])
    return CampaignSpec(runs=int(campaign["runs"]), seed=int(campaign["seed"]), vary=vary)


def stored_progress(campaign: dict[str, Any]) -> dict[str, Any]:
    """Progress of a campaign that is not running here, from its stored counts."""
    done, runs = int(campaign["done"]), int(campaign["runs"])
    return {
        "done": done,
        "runs": runs,
        "fraction": done / runs if runs else 1.0,
        "succeeded": int(campaign["succeeded"]),
        "success_rate": campaign["succeeded"] / done if done else None,
        "elapsed_s": float(campaign["wall_time_s"] or 0.0),
        "eta_s": None,
    }


class CampaignRunner:
    """Start, follow and cancel campaigns; at most ``settings.campaigns_at_once`` at a time."""

    def __init__(self, store: Store, settings: Settings) -> None:
        self.store = store
        self.settings = settings
        self._active: dict[str, LiveCampaign] = {}
        self._lock = threading.Lock()
        self._closing = False

    def engine(self) -> Engine:
        """A fresh engine: Dask when a scheduler is configured, else the local process pool."""
        if self.settings.dask_scheduler:
            return dask_engine(self.settings.dask_scheduler)
        # Niced like the run workers: campaigns are batch work, the API must stay quick.
        workers = self.settings.campaign_workers or self.settings.workers
        return local_engine(workers, nice=WORKER_NICE)

    def live(self, ident: str) -> LiveCampaign | None:
        """The live state of a campaign running here (None when it is not)."""
        return self._active.get(ident)

    def live_summary(
        self, ident: str, compute: Callable[[], dict[str, Any]]
    ) -> dict[str, Any] | None:
        """The summary so far of a running campaign, recomputed at most every 2 s.

        It is made from the stored rows, so it waits for the first batch of them: a summary of
        no rows, kept for 2 s while runs already count as done, would contradict the progress.
        """
        live = self._active.get(ident)
        if live is None or live.stored == 0:
            return None
        now = time.monotonic()
        stale = live.summary_rows != live.stored and now - live.summary_at >= LIVE_SUMMARY_S
        if live.summary is None or stale:
            live.summary_rows, live.summary_at = live.stored, now
            live.summary = compute()
        return live.summary

    def start(self, campaign: dict[str, Any], spec: CampaignSpec, mission: Mission) -> None:
        """Run a stored, queued campaign in a new thread; CampaignLimitError when full."""
        with self._lock:
            if self._closing:
                raise RuntimeError("the service is stopping")
            if len(self._active) >= self.settings.campaigns_at_once:
                raise CampaignLimitError(
                    f"{len(self._active)} campaigns are already running (the limit is "
                    f"{self.settings.campaigns_at_once}); cancel one or wait until one finishes"
                )
            live = LiveCampaign(runs=int(campaign["runs"]))
            self._active[campaign["id"]] = live
        live.thread = threading.Thread(
            target=self._run,
            args=(campaign["id"], spec, mission, live),
            name=f"weed-campaign-{campaign['id']}",
            daemon=True,
        )
        live.thread.start()

    def cancel(self, ident: str) -> bool:
        """Ask a running campaign to stop; False when it is not running here."""
        live = self._active.get(ident)
        if live is None:
            return False
        live.cancel.set()
        return True

    def stop(self, timeout_s: float = 5.0) -> None:
        """Stop every campaign (the service is going down); they end as interrupted."""
        with self._lock:
            self._closing = True
            active = list(self._active.items())
        for _, live in active:
            live.cancel.set()
        deadline = time.monotonic() + timeout_s
        for ident, live in active:
            if live.thread is not None:
                live.thread.join(max(0.0, deadline - time.monotonic()))
            self.store.finish_campaign_if_active(ident, "interrupted", error=INTERRUPTED_MESSAGE)

    # --- the campaign thread ----------------------------------------------------------------

    def _run(self, ident: str, spec: CampaignSpec, mission: Mission, live: LiveCampaign) -> None:
        batch: list[dict[str, Any]] = []
        deleted: list[bool] = []
        last_flush = time.monotonic()

        def flush() -> None:
            nonlocal last_flush
            if batch and not deleted:
                try:
                    self.store.add_campaign_rows(ident, batch)
                    live.stored += len(batch)
                except sqlite3.IntegrityError:
                    # Its mission (and so the campaign) was deleted: stop, nothing to keep.
                    deleted.append(True)
                    live.cancel.set()
                batch.clear()
            last_flush = time.monotonic()

        def on_row(row: RunRow) -> None:
            live.done += 1
            live.succeeded += row.status == "completed"
            batch.append(row.to_dict())
            if len(batch) >= FLUSH_ROWS or time.monotonic() - last_flush >= FLUSH_INTERVAL_S:
                flush()

        status, fields = "completed", {}
        try:
            engine = self.engine()
            self.store.update_campaign(
                ident, status="running", started_at=now_iso(), engine=engine.name
            )
            summary = run_campaign(mission, spec, engine, on_row=on_row, cancel=live.cancel)
            flush()
            summary.pop("rows", None)  # stored row by row already; the summary stays small
            fields = {"summary": summary, "wall_time_s": time.monotonic() - live.started}
            if live.cancel.is_set():
                status = "interrupted" if self._closing else "cancelled"
        except Exception as exc:  # keep the rows that came in; say why the rest did not
            log.exception("campaign %s failed", ident)
            try:
                flush()
            except Exception:
                log.exception("campaign %s: rows could not be stored", ident)
            status = "failed"
            fields = {"error": str(exc) or type(exc).__name__}
        if deleted:
            log.info("campaign %s stopped: its mission was deleted", ident)
        if self._closing and status != "completed":
            status, fields["error"] = "interrupted", INTERRUPTED_MESSAGE
        fields.setdefault("wall_time_s", time.monotonic() - live.started)
        try:
            self.store.finish_campaign_if_active(ident, status, **fields)
        finally:
            with self._lock:
                self._active.pop(ident, None)


def summary_of_rows(store: Store, campaign: dict[str, Any], mission: Mission) -> dict[str, Any]:
    """The summary of a campaign's stored rows (one running, or one ended without its own)."""
    rows, last_seq = [], 0
    for d in store.iter_campaign_rows(campaign["id"]):
        rows.append(RunRow.from_dict(d))
        last_seq = max(last_seq, int(d["seq"]))
    summary = summarize(rows, spec_from(campaign), mission)
    # Which rows these figures are of: a live page draws its table, map and charts from the
    # rows up to this seq, so one redraw shows one snapshot (rows stored later wait for the next).
    summary.update(
        engine=campaign["engine"] or None, wall_time_s=campaign["wall_time_s"], rows_seq=last_seq
    )
    return summary
