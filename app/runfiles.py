"""Read run logs for the views, with a small cache: a run's map, plots and slider are fetched
together, and parsing the MCAP once for all three keeps them quick (also when they ask at the
same moment: :class:`app.oncecache.OnceCache` parses a log once for all of them)."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Final

from app.errors import ApiError
from app.oncecache import OnceCache
from weed_core.runlog import RunData, topics

CACHE_RUNS = 4

# (path, size, modification time): a log replaced in place is parsed again
FileKey = tuple[str, int, int]
_cache: OnceCache[FileKey, RunData] = OnceCache(CACHE_RUNS)

# What the views (app.runviewcache) and the image list read of a simulated run's log: the pose
# (always read), its estimate, the module angles, the drivers and the events; not /tf, the
# wheels, the status, GPS, compass, sonar or camera. The first view of a new run waits for this
# parse: a finale's log reads in 0.68 of the whole read's time (0.077 against 0.114 s, median
# of 12 alternated reads at a load average of 3.4), and every view is the same bytes as from
# the whole read (tests/api/test_run_view_cache.py).
VIEW_TOPICS: Final = frozenset(
    {topics.POSE_ESTIMATE, topics.EVENTS, topics.MODULES, topics.DRIVERS}
)
_views: OnceCache[FileKey, RunData] = OnceCache(CACHE_RUNS)


def _reader() -> Any:
    try:
        from weed_core.runlog import read_run  # type: ignore[attr-defined]
    except ImportError:
        raise ApiError(
            409, "this service cannot read run logs yet (weed_core.runlog.read_run is missing)"
        ) from None
    return read_run


def read_log(path: Path, topics: frozenset[str] | None = None) -> RunData:
    """Parse a log (no cache; all topics unless ``topics``): raises whatever the reader raises
    for a broken file."""
    data: RunData = _reader()(path, topics=topics)
    return data


def file_key(path: Path) -> FileKey:
    """What names one version of a log file: its path, size and modification time."""
    st = path.stat()
    return (str(path), st.st_size, st.st_mtime_ns)


def load_run(path: Path) -> RunData:
    """The run in ``path`` as arrays, cached by path, size and modification time."""
    return _cache.get(file_key(path), lambda: read_log(path))


def load_for_views(path: Path, run: dict[str, Any]) -> RunData:
    """The run in ``path`` as the views and the image list need it, cached like load_run.

    A log our simulator wrote is read without the topics none of them draws (VIEW_TOPICS);
    an imported log is read whole, its topics being somebody else's.
    """
    if run.get("status") == "imported":
        return load_run(path)
    return _views.get(file_key(path), lambda: read_log(path, VIEW_TOPICS))


def forget(path: Path) -> None:
    """Drop a log from the caches (it was deleted or replaced)."""
    _cache.forget(lambda key: key[0] != str(path))
    _views.forget(lambda key: key[0] != str(path))
