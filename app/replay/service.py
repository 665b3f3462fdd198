"""The replay as a service of the web app: started with it, runs opened on demand.

:func:`start_replay_server` reads the app's settings: ``replay_port`` (default 8081) and the
interface ``replay_host``, else the app's own ``host``, else 127.0.0.1 (so ``weed serve --host
0.0.0.0`` in a container publishes the replay too, and a plain ``weed serve`` keeps it local).
:func:`replay_url` loads a run's log into the server the first time it is asked for and
returns the link that opens it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from app.replay.loading import load_run_file
from app.replay.server import ReplayServer

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8081


def start_replay_server(settings: Any = None) -> ReplayServer:
    """Start a replay server for the app (its own port; 127.0.0.1 unless the settings say)."""
    host = getattr(settings, "replay_host", None) or getattr(settings, "host", None)
    port = getattr(settings, "replay_port", None)
    return ReplayServer(host=str(host or DEFAULT_HOST), port=int(port or DEFAULT_PORT))


def replay_url(
    server: ReplayServer,
    run_id: str,
    log_path: Path,
    browser_host: str | None = None,
    base: str | None = None,
) -> str:
    """Load a run's log into the replay (first time only) and return the URL that opens it.

    ``browser_host`` is the host name the user's browser reached the web app with, so the
    link works through Docker port mappings and LAN addresses; ``base`` (the app's
    ``replay_url`` setting) overrides it. Raises ValueError naming the file when the log
    cannot be read.
    """
    if not server.has_run(run_id):
        server.open(run_id, load_run_file(log_path))
    return server.url_for(run_id, host=browser_host, base=base)
