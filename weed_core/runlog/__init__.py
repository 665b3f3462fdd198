"""Run logs: the MCAP writer (a Recorder), the reader, and RunData, the run as arrays."""

from weed_core.runlog.data import RunData, RunInfo, from_memory
from weed_core.runlog.errors import (
    CorruptLogError,
    EmptyLogError,
    LogTooLargeError,
    NotMcapError,
    RunLogError,
)
from weed_core.runlog.overview import iter_events, summarize_log
from weed_core.runlog.reader import RUN_TOPICS, read_run
from weed_core.runlog.track import track_geojson
from weed_core.runlog.writer import McapRecorder

__all__ = [
    "RUN_TOPICS",
    "CorruptLogError",
    "EmptyLogError",
    "LogTooLargeError",
    "McapRecorder",
    "NotMcapError",
    "RunData",
    "RunInfo",
    "RunLogError",
    "from_memory",
    "iter_events",
    "read_run",
    "summarize_log",
    "track_geojson",
]
