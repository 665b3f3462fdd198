"""Dependencies shared by the routers, as ``Annotated`` aliases.

The three hottest reads (health, the mission list, one mission) take the ``Request`` and call
the ``get_*`` functions themselves: FastAPI's dependency solving was a third of their CPU time
(bench/bench_api.py), and they are what 50 browser tabs poll.
"""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, Request

from app.cache import ResponseCache
from app.campaigns import CampaignRunner
from app.jobs import JobRunner
from app.planjob import PlanRunner
from app.settings import Settings
from app.store import Store


async def get_settings(request: Request) -> Settings:
    """The service settings."""
    settings: Settings = request.app.state.settings
    return settings


async def get_store(request: Request) -> Store:
    """The SQLite store."""
    store: Store = request.app.state.store
    return store


async def get_jobs(request: Request) -> JobRunner:
    """The simulation job runner."""
    jobs: JobRunner = request.app.state.jobs
    return jobs


async def get_campaigns(request: Request) -> CampaignRunner:
    """The campaign runner."""
    runner: CampaignRunner = request.app.state.campaigns
    return runner


async def get_plans(request: Request) -> PlanRunner:
    """The plan runner."""
    runner: PlanRunner = request.app.state.plans
    return runner


async def get_cache(request: Request) -> ResponseCache:
    """The cache of serialized mission responses."""
    cache: ResponseCache = request.app.state.cache
    return cache


SettingsDep = Annotated[Settings, Depends(get_settings)]
StoreDep = Annotated[Store, Depends(get_store)]
JobsDep = Annotated[JobRunner, Depends(get_jobs)]
CampaignsDep = Annotated[CampaignRunner, Depends(get_campaigns)]
CacheDep = Annotated[ResponseCache, Depends(get_cache)]
PlansDep = Annotated[PlanRunner, Depends(get_plans)]
