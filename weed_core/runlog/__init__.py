"""Run logs: the MCAP writer (a Recorder), the reader, and RunData, the run as arrays."""

from weed_core.runlog.data import RunData, RunInfo, from_memory

__all__ = ["RunData", "RunInfo", "from_memory"]
