"""The run views as the JSON bytes they are sent as, made once per version of a log.

When a run ends the browser asks for its map, plots, slider and comparison within a few tens
of milliseconds. Before this cache each answer was rebuilt per request from the parsed log and
encoded by FastAPI: the comparison cost 160-280 ms per request under load (load average 14-16,
bench/bench_run_wait.py), and the hook and the first request parsed the log twice at the same
time. Now the completion hook (``app.main``) makes the views the browser asks for first, in its
order, as soon as the job has returned; a request that arrives meanwhile waits for that work
instead of repeating it (:class:`app.oncecache.OnceCache`).

The bytes are what the routes sent before: :func:`app.conditional.json_bytes` encodes as
FastAPI's JSONResponse does, and ``tests/api/test_run_view_cache.py`` checks each view against
``json_bytes`` of the readable :mod:`app.runviews` / :mod:`weed_core.runlog.compare` call.
A key names the log file's version (path, size, modification time), the view and its
parameters, and the mission revision it draws: a replaced log or a new revision of an imported
run's mission is another key; nothing is kept across a restart.
"""

from __future__ import annotations

import contextlib
from pathlib import Path
from typing import Any

from app import runfiles, runviews
from app.conditional import json_bytes
from app.errors import ApiError
from app.jsonsafe import json_safe
from app.oncecache import OnceCache
from app.store import NotFoundError, Store

# Four views of the last few runs: a finale's are 14 + 179 + 195 + 2 KB.
CACHE_VIEWS = 64
# What the browser asks for when it opens a run (static/js/api.js defaults).
SERIES_POINTS = 2000
TRACK_POINTS = 5000

MissionKey = tuple[str, int] | None
ViewKey = tuple[runfiles.FileKey, str, tuple[Any, ...]]
_views: OnceCache[ViewKey, bytes] = OnceCache(CACHE_VIEWS)


def mission_key(store: Store, run: dict[str, Any]) -> MissionKey:
    """The (mission id, revision) a run's views draw: the one it ran, else the current one."""
    mission_id = run.get("mission_id")
    if not mission_id:
        return None
    if run.get("mission_revision"):
        return (str(mission_id), int(run["mission_revision"]))
    try:
        return (str(mission_id), store.current_revision(mission_id))
    except NotFoundError:
        return None


def mission_body(store: Store, key: MissionKey) -> dict[str, Any] | None:
    """The mission JSON of that revision (None when there is none)."""
    if key is None:
        return None
    try:
        return store.get_revision(*key)
    except NotFoundError:
        return None


def trajectory(store: Store, run: dict[str, Any], path: Path, tolerance_m: float) -> bytes:
    """``GET /api/runs/{id}/trajectory``: the track, the planned routes and the events."""
    mission = mission_key(store, run)

    def make() -> bytes:
        data = runfiles.load_for_views(path, run)
        body = mission_body(store, mission)
        return json_bytes(runviews.trajectory_geojson(data, body, tolerance_m))

    return _views.get((runfiles.file_key(path), "trajectory", (tolerance_m, mission)), make)


def series(run: dict[str, Any], path: Path, max_points: int) -> bytes:
    """``GET /api/runs/{id}/series``: the signals over time for the plots."""

    def make() -> bytes:
        return json_bytes(runviews.series(runfiles.load_for_views(path, run), max_points))

    return _views.get((runfiles.file_key(path), "series", (max_points,)), make)


def track(run: dict[str, Any], path: Path, max_points: int) -> bytes:
    """``GET /api/runs/{id}/track``: the pose over time for the slider."""

    def make() -> bytes:
        return json_bytes(runviews.track(runfiles.load_for_views(path, run), max_points))

    return _views.get((runfiles.file_key(path), "track", (max_points,)), make)


def comparison(
    store: Store,
    run: dict[str, Any],
    path: Path,
    route: str | None,
    other: tuple[dict[str, Any], Path] | None = None,
) -> bytes:
    """``GET /api/runs/{id}/comparison``: the run against its plan (and ``other``'s log).

    Raises ApiError 409 when neither the store nor the log has a plan, CompareError when the
    run cannot be compared with it.
    """
    from weed_core.runlog.compare import compare_run, compare_runs

    mission = mission_key(store, run)
    other_key = None if other is None else runfiles.file_key(other[1])

    def make() -> bytes:
        data = runfiles.load_for_views(path, run)
        plan = mission_body(store, mission) or data.info.mission
        if not plan or not plan.get("routes"):
            raise ApiError(
                409, f"run {run['id']!r} has no plan to compare with: import it under a mission"
            )
        if other is None:
            return json_bytes(json_safe(compare_run(data, plan, route=route)))
        second = runfiles.load_for_views(other[1], other[0])
        return json_bytes(json_safe(compare_runs(data, second, plan, route=route)))

    key = (runfiles.file_key(path), "comparison", (route, mission, other_key))
    return _views.get(key, make)


def prepare(store: Store, run_id: str, path: Path) -> None:
    """Make the views the browser asks for when it opens a finished run, in its order."""
    from weed_core.runlog.compare import CompareError

    run = store.get_run(run_id)
    trajectory(store, run, path, runviews.DEFAULT_TOLERANCE_M)
    series(run, path, SERIES_POINTS)  # the plots and the slider are asked with the map
    track(run, path, TRACK_POINTS)
    with contextlib.suppress(ApiError, CompareError):  # no plan or no track: the request says so
        comparison(store, run, path, None)


def forget(path: Path) -> None:
    """Drop the views of a log (it was deleted or replaced), and its parsed arrays."""
    _views.forget(lambda key: key[0][0] != str(path))
    runfiles.forget(path)
