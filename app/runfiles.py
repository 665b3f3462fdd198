"""Read run logs for the views, with a small cache: a run's map, plots and slider are fetched
together, and parsing the MCAP once for all three keeps them quick (also when they ask at the
same moment: :class:`app.oncecache.OnceCache` parses a log once for all of them)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from app.errors import ApiError
from app.oncecache import OnceCache
from weed_core.runlog import RunData

CACHE_RUNS = 4

# (path, size, modification time): a log replaced in place is parsed again
FileKey = tuple[str, int, int]
_cache: OnceCache[FileKey, RunData] = OnceCache(CACHE_RUNS)


def _reader() -> Any:
    try:
        from weed_core.runlog import read_run  # type: ignore[attr-defined]
    except ImportError:
        raise ApiError(
            409, "this service cannot read run logs yet (weed_core.runlog.read_run is missing)"
        ) from None
    return read_run


def read_log(path: Path) -> RunData:
    """Parse a log (no cache): raises whatever the reader raises for a broken file."""
    data: RunData = _reader()(path)
    return data


def file_key(path: Path) -> FileKey:
    """What names one version of a log file: its path, size and modification time."""
    st = path.stat()
    return (str(path), st.st_size, st.st_mtime_ns)


def load_run(path: Path) -> RunData:
    """The run in ``path`` as arrays, cached by path, size and modification time."""
    return _cache.get(file_key(path), lambda: read_log(path))


def forget(path: Path) -> None:
    """Drop a log from the cache (it was deleted or replaced)."""
    _cache.forget(lambda key: key[0] != str(path))
