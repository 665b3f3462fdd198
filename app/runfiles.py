"""Read run logs for the views, with a small cache: a run's map, plots and slider are fetched
together, and parsing the MCAP once for all three keeps them quick."""

from __future__ import annotations

import threading
from collections import OrderedDict
from pathlib import Path
from typing import Any

from app.errors import ApiError
from weed_core.runlog import RunData

CACHE_RUNS = 4

_lock = threading.Lock()
_cache: OrderedDict[tuple[str, int, int], RunData] = OrderedDict()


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


def load_run(path: Path) -> RunData:
    """The run in ``path`` as arrays, cached by path, size and modification time."""
    st = path.stat()
    key = (str(path), st.st_size, st.st_mtime_ns)
    with _lock:
        hit = _cache.get(key)
        if hit is not None:
            _cache.move_to_end(key)
            return hit
    data = read_log(path)
    with _lock:
        _cache[key] = data
        while len(_cache) > CACHE_RUNS:
            _cache.popitem(last=False)
    return data


def forget(path: Path) -> None:
    """Drop a log from the cache (it was deleted or replaced)."""
    with _lock:
        for key in [k for k in _cache if k[0] == str(path)]:
            del _cache[key]
