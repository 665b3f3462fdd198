"""The replay as a service of the web app: started with it, runs opened on demand.

:func:`start_replay_server` reads the app's settings: ``replay_port`` (default 8081) and the
interface ``replay_host``, else the app's own ``host``, else 127.0.0.1 (so ``weed serve --host
0.0.0.0`` in a container publishes the replay too, and a plain ``weed serve`` keeps it local).
:func:`replay_url` loads a run's log into the server the first time it is asked for and
returns the link that opens it; :func:`load_run_file` reads a log through the run-log reader.
"""

from __future__ import annotations

import inspect
from pathlib import Path
from typing import Any

from app.replay.gate import ReplayGate
from app.replay.pictures import load_pictures
from app.replay.server import ReplayServer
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
    # The replay needs poses, module angles, camera frames, events and status; when the reader
    # can skip the rest (wheels, drivers, sensors, transforms) a long log loads several times
    # faster, so ask for just those.
    kwargs: dict[str, Any] = {}
    if "topics" in inspect.signature(read_run).parameters:
        kwargs["topics"] = _replay_topics()
    try:
        data: RunData = read_run(path, **kwargs)
    except unreadable as exc:
        raise ValueError(f"cannot read run log {path.name}: {exc}") from exc
    if len(data.t_s) == 0:
        raise ValueError(f"{path}: the log holds no robot states to replay")
    return data


def _replay_topics() -> set[str]:
    from weed_core.runlog import topics as tp

    return {tp.POSE, tp.MODULES, tp.STATUS, tp.CAMERA, tp.EVENTS}


DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8081


def start_replay_server(settings: Any = None, gate: ReplayGate | None = None) -> ReplayServer:
    """Start a replay server for the app (its own port; 127.0.0.1 unless the settings say)."""
    host = getattr(settings, "replay_host", None) or getattr(settings, "host", None)
    port = getattr(settings, "replay_port", None)
    return ReplayServer(
        host=str(host or DEFAULT_HOST), port=DEFAULT_PORT if port is None else int(port), gate=gate
    )


def replay_url(
    server: ReplayServer,
    run_id: str,
    log_path: Path,
    browser_host: str | None = None,
    base: str | None = None,
    t_s: float | None = None,
) -> str:
    """Load a run's log into the replay (first time only) and return the URL that opens it.

    ``browser_host`` is the host name the user's browser reached the web app with, so the
    link works through Docker port mappings and LAN addresses; ``base`` (the app's
    ``replay_url`` setting) overrides it; ``t_s`` is the time the tab opens at. Raises
    ValueError naming the file when the log cannot be read.
    """
    if not server.has_run(run_id):
        data = load_run_file(log_path)
        server.open(run_id, data, pictures=load_pictures(log_path, data))
    return server.url_for(run_id, host=browser_host, base=base, t_s=t_s)
