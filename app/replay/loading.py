"""Read a run log into RunData for replay, through the run-log reader of :mod:`weed_core.runlog`."""

from __future__ import annotations

from pathlib import Path

from weed_core.runlog.data import RunData


def load_run_file(path: Path) -> RunData:
    """Read an MCAP run log; raise ValueError naming the file when it cannot be replayed."""
    import weed_core.runlog as runlog

    read_run = getattr(runlog, "read_run", None)
    if read_run is None:  # the reader lands with the run-log work
        raise ValueError("this build has no MCAP reader (weed_core.runlog.read_run)")
    # The reader's own errors (RunLogError) name the file and the problem already.
    unreadable: tuple[type[Exception], ...] = (
        OSError,
        ValueError,
        getattr(runlog, "RunLogError", ValueError),
    )
    try:
        data: RunData = read_run(path)
    except unreadable as exc:
        raise ValueError(f"cannot read run log {path.name}: {exc}") from exc
    if len(data.t_s) == 0:
        raise ValueError(f"{path}: the log holds no robot states to replay")
    return data
