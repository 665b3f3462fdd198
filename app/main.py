"""The FastAPI application: ``create_app(settings)``."""

from __future__ import annotations

import asyncio
import gc
import logging
from collections.abc import AsyncIterator, Callable
from contextlib import asynccontextmanager
from pathlib import Path
from typing import Any

from fastapi import FastAPI
from fastapi.staticfiles import StaticFiles
from starlette.types import ASGIApp, Receive, Scope, Send

from app import runviewcache
from app.access import resolve_access
from app.cache import ResponseCache
from app.campaigns import CampaignRunner
from app.errors import install_handlers
from app.examples import load_examples
from app.guard import Guard
from app.hotreads import HotReads
from app.importpool import ImportPool
from app.jobs import JobRunner
from app.limits import BodyLimitMiddleware
from app.links import LinkRegistry
from app.openapi import fallback, openapi_document
from app.parsepool import ParsePool
from app.planjob import PlanRunner
from app.routers import (
    auth,
    campaigns,
    health,
    links,
    missions,
    places,
    plans,
    replay,
    replay_proxy,
    runs,
    static,
    tiles,
)
from app.settings import Settings
from app.store import Store
from app.throttle import Failures
from app.tileregistry import TileRegistry, split_tiles_setting
from weed_core import __version__

log = logging.getLogger("weed.app")


def create_app(settings: Settings | None = None) -> FastAPI:
    """Build the app; the store opens and the workers start when it starts serving."""
    settings = settings or Settings()
    data_dir = settings.data_dir.resolve()
    data_dir.mkdir(mode=0o700, parents=True, exist_ok=True)
    if data_dir.stat().st_mode & 0o077:
        log.warning(
            "the data folder %s can be read by other local users (chmod 700 it to stop that)",
            data_dir,
        )
    settings = settings.model_copy(update={"data_dir": data_dir})
    settings.runs_dir.mkdir(parents=True, exist_ok=True)
    access = resolve_access(settings)  # before serving: a bad token setting stops the start
    # Opened before serving: a bad --tiles file stops the start with its message (TilePackError).
    tile_packs = TileRegistry(settings.tiles_dir)
    tile_packs.load_given(split_tiles_setting(settings.tiles))
    tile_packs.load_uploaded()

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        # Uploads cut short by a crash leave .part files; nothing else is kept in tmp.
        for stale in (settings.data_dir / "tmp").glob("*.part"):
            stale.unlink(missing_ok=True)
        store = Store(settings.db_path)
        interrupted = store.mark_interrupted()
        if interrupted:
            log.warning("marked %d runs interrupted by the last stop", len(interrupted))
        if stopped := store.mark_campaigns_interrupted():
            log.warning("marked %d campaigns interrupted by the last stop", len(stopped))
        if plans_stopped := store.mark_plans_interrupted():
            log.warning("marked %d plans interrupted by the last stop", plans_stopped)
        if settings.load_examples:
            load_examples(store, settings.examples_dir)

        def preload(run_id: str) -> None:
            # The browser asks for these the moment it hears the run has ended.
            path = settings.runs_dir / f"{run_id}.mcap"
            if path.is_file():
                runviewcache.prepare(store, run_id, path)

        jobs = JobRunner(
            store,
            workers=settings.workers,
            queue_size=settings.queue_size,
            task=settings.job_task,
            on_completed=preload,
        )
        await jobs.start()
        app.state.store, app.state.jobs = store, jobs
        app.state.campaigns = CampaignRunner(store, settings)
        app.state.links = LinkRegistry(store, settings)
        app.state.plans = PlanRunner(store, settings)
        app.state.parse_pool = ParsePool(settings.parse_workers)
        app.state.parse_pool.warm()
        app.state.import_pool = ImportPool(
            settings.import_workers,
            settings.import_waiting,
            settings.import_cpu_s,
            settings.import_memory_bytes,
        )
        app.state.import_pool.warm()
        # What imports and startup made (~100k objects) lives as long as the service: out of
        # the collector's sight, a full collection scans only what requests made instead of
        # stopping every request for 40-70 ms (2-core VM). No gc.collect() first: with the
        # workers starting it took 250 ms, to free a little startup garbage.
        gc.freeze()
        try:
            yield
        finally:
            await asyncio.to_thread(app.state.campaigns.stop)
            await asyncio.to_thread(app.state.links.close_all)  # their runs end completed
            await asyncio.to_thread(app.state.plans.stop)
            await jobs.stop()
            app.state.parse_pool.close()
            app.state.import_pool.close()
            store.close()
            tile_packs.close()

    app = WeedApp(
        title="weed mission planner",
        version=__version__,
        description="Plan missions for the weed robot, simulate them, replay their logs.",
        lifespan=lifespan,
    )
    app.state.settings = settings
    app.state.access = access
    app.state.failures = Failures()  # wrong sign-ins and bearer tokens, per client address
    if settings.fast_reads:
        app.hot_reads()
    app.guard()
    app.state.cache = ResponseCache()
    app.state.tiles = tile_packs
    install_handlers(app)
    app.add_middleware(BodyLimitMiddleware, limit_for=_limits(settings))
    app.include_router(health.router)
    app.include_router(missions.router)
    app.include_router(runs.router)
    app.include_router(campaigns.router)
    app.include_router(links.router)
    app.include_router(plans.router)
    app.include_router(replay.router)
    app.include_router(replay_proxy.router)
    app.include_router(auth.router)
    app.include_router(tiles.router)
    app.include_router(places.router)
    app.include_router(static.router)
    app.include_router(fallback)  # /api paths no route took: 405 or 404, not the static files
    static_dir = Path(settings.static_dir)
    if static_dir.is_dir():
        # Mounted last: /api and /vendor routes take precedence over files of the same name.
        app.mount("/", StaticFiles(directory=static_dir, html=True), name="ui")
    else:
        log.warning("no UI at %s: only the API is served", static_dir)
    return app


class WeedApp(FastAPI):
    """FastAPI with :class:`app.hotreads.HotReads` in front of all of it (unless the setting
    ``fast_reads`` is off), and the access
    :class:`app.guard.Guard` in front of that (so the fast answers are checked too).

    What FastAPI does before its routes (its telemetry check reads the environment on every
    request, then the error handlers, FastAPI's body limit and ours) cost about 7 us of the
    10 us a cached read took behind them.
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self._front: ASGIApp = super().__call__

    def hot_reads(self) -> None:
        """Answer the polled reads from memory ahead of FastAPI (before :meth:`guard`)."""
        self._front = HotReads(self._front, self.state)

    def guard(self) -> None:
        """Put the access checks in front of everything (once ``state.access`` is set)."""
        self._front = Guard(self._front, self.state.access, self.state.failures)

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        await self._front(scope, receive, send)

    def openapi(self) -> dict[str, Any]:
        """The OpenAPI document, with the errors each route answers (app.openapi)."""
        return openapi_document(self)


def _limits(settings: Settings) -> Callable[[str], int]:
    def limit_for(path: str) -> int:
        if path == "/api/runs/import":
            return settings.max_log_upload_bytes
        if path == "/api/tiles":
            return settings.max_tile_upload_bytes
        if path == "/api/missions/import":
            return settings.max_mission_upload_bytes
        return settings.max_body_bytes

    return limit_for
