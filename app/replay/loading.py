"""Read a run log into RunData for replay, through the run-log reader of :mod:`weed_core.runlog`."""

from __future__ import annotations

from pathlib import Path

from weed_core.runlog.data import RunData


def load_run_file(path: Path) -> RunData:
    """Read an MCAP run log; raise ValueError naming the file when it cannot be replayed."""
    try:
        from weed_core.runlog import read_run  # type: ignore[attr-defined]
    except ImportError as exc:  # the reader lands with the run-log work
        raise ValueError("this build has no MCAP reader (weed_core.runlog.read_run)") from exc
    try:
        data: RunData = read_run(path)
    except (OSError, ValueError) as exc:
        raise ValueError(f"{path}: cannot read run log: {exc}") from exc
    if len(data.t_s) == 0:
        raise ValueError(f"{path}: the log holds no robot states to replay")
    return data
