"""The replay as a service of the web app: started once at startup, runs opened on demand.

The web app calls :func:`start_replay_server` with its settings (fields ``replay_host``,
default 127.0.0.1, and ``replay_port``, default 8081; missing fields take those defaults) and
:func:`replay_url` when a user asks to replay a run: the run's log is read into the server the
first time, and the URL that opens it in a browser is returned.
"""

from __future__ import annotations

import threading
from pathlib import Path
from typing import Any

from app.replay.loading import load_run_file
from app.replay.server import ReplayServer

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8081

_lock = threading.Lock()
_server: ReplayServer | None = None


def start_replay_server(settings: Any = None) -> ReplayServer:
    """Start the process's replay server (once; later calls return the running one)."""
    global _server
    with _lock:
        if _server is None:
            host = str(getattr(settings, "replay_host", DEFAULT_HOST) or DEFAULT_HOST)
            port = int(getattr(settings, "replay_port", DEFAULT_PORT) or DEFAULT_PORT)
            _server = ReplayServer(host=host, port=port)
        return _server


def replay_server() -> ReplayServer | None:
    """The running replay server, or None before :func:`start_replay_server`."""
    return _server


def stop_replay_server() -> None:
    """Stop the replay server (app shutdown)."""
    global _server
    with _lock:
        if _server is not None:
            _server.stop()
            _server = None


def replay_url(
    server: ReplayServer, run_id: str, log_path: Path, browser_host: str | None = None
) -> str:
    """Load a run's log into the replay (first time only) and return the URL that opens it.

    ``browser_host`` is the host name the user's browser reached the web app with (the
    request's ``Host``), so the link works through Docker port mappings and LAN addresses.
    Raises ValueError (naming the file) when the log cannot be read.
    """
    if not server.has_run(run_id):
        server.open(run_id, load_run_file(log_path))
    return server.url_for(run_id, host=browser_host)
