"""ReplayServer: one viser server on one port holding several runs, one scene per browser tab.

How a tab picks its run. viser's browser client strips the page's query string before it opens
its websocket, so a ``?run=`` on the page is invisible to the server. It does honour
``?websocket=<url>``, and the server sees the websocket request's path; :meth:`url_for` puts
the run there (``/?websocket=ws://host:port/run/<id>``). A tab without it (or with a run that is
not loaded) gets the most recently opened run, and every tab has a *Run* dropdown to switch.
All scene nodes and controls are per client (``client.scene``, ``client.gui``), so two people
replaying two runs do not disturb each other. One port keeps the deployment to one published
replay port; a process-per-run design would need a port range and buys nothing here.
"""

from __future__ import annotations

import asyncio
import math
import threading
import time
import urllib.parse
from collections import OrderedDict
from typing import Any

import viser

from app.replay.gate import ReplayGate
from app.replay.model import ReplayRun, prepare_run
from app.replay.pictures import Picture
from app.replay.view import ClientView
from weed_core.runlog.data import RunData

RUN_PATH_PREFIX = "/run/"
PLAY_RATE_HZ = 30.0
MAX_RUNS = 16  # loaded runs kept in memory; the least recently opened goes first


def _connection(server: viser.ViserServer, client_id: int) -> Any:
    """Return the websockets connection of a client, if viser exposes it (else None).

    This reads a private attribute of viser 1.x (its live websockets connections);
    tests/replay/test_viser_coupling.py fails with a clear message when viser changes it.
    """
    try:
        return server._websock_server._live_connections.get(client_id)
    except AttributeError:
        return None


def _request_path(conn: Any) -> str | None:
    """Return the websocket request path a client connected with (None when unknown)."""
    request = getattr(conn, "request", None)
    return str(request.path) if request is not None else None


def _request_headers(conn: Any) -> dict[str, str] | None:
    """The handshake's headers (a case-insensitive websockets Headers), or None when unknown."""
    request = getattr(conn, "request", None)
    return request.headers if request is not None else None  # type: ignore[no-any-return]


def start_time_from_path(path: str | None) -> float | None:
    """Extract the opening time ``t`` (s) from a websocket path ``/run/<id>?t=12.5``, else None."""
    if not path or "?" not in path:
        return None
    values = urllib.parse.parse_qs(path.partition("?")[2]).get("t")
    try:
        t_s = float(values[0]) if values else math.nan
    except ValueError:
        return None
    return t_s if math.isfinite(t_s) and t_s >= 0.0 else None


def run_id_from_path(path: str | None) -> str | None:
    """Extract ``<id>`` from a websocket path ``/run/<id>`` (URL-decoded), else None."""
    if not path:
        return None
    path = path.partition("?")[0]
    if not path.startswith(RUN_PATH_PREFIX):
        return None
    run_id = urllib.parse.unquote(path[len(RUN_PATH_PREFIX) :]).strip("/")
    return run_id or None


class ReplayServer:
    """A viser server that replays runs; each connected browser gets its own scene and timeline.

    Parameters
    ----------
    host : str
        Interface to bind; 127.0.0.1 by default (viser itself would bind every interface).
    port : int
        Port to ask for; viser takes the next free one if it is busy, so read :attr:`port`.
    gate : ReplayGate
        Who may connect (:mod:`app.replay.gate`); default: direct connections from this
        machine's loopback names and the replay's own page.
    """

    def __init__(
        self, host: str = "127.0.0.1", port: int = 8081, gate: ReplayGate | None = None
    ) -> None:
        self.host = host
        self.gate = gate if gate is not None else ReplayGate()
        self._server = viser.ViserServer(host=host, port=port, verbose=False)
        # Share links need the internet and would publish the run: hide the button.
        self._server.gui.configure_theme(control_width="large", show_share_button=False)
        self.port: int = int(self._server.get_port())
        self._runs: OrderedDict[str, ReplayRun] = OrderedDict()
        self._views: dict[int, ClientView] = {}
        self._lock = threading.RLock()
        self._stop = threading.Event()
        self._server.on_client_connect(self._on_connect)
        self._server.on_client_disconnect(self._on_disconnect)
        self._clock = threading.Thread(target=self._play_loop, name="replay-clock", daemon=True)
        self._clock.start()

    # --- runs --------------------------------------------------------------------------------

    def open(
        self,
        run_id: str,
        data: RunData,
        title: str | None = None,
        pictures: list[Picture] | None = None,
    ) -> str:
        """Load a run (replacing one with the same id); return the path that selects it.

        The returned path (``/run/<id>``) is what :meth:`url_for` wraps into a page URL.
        """
        run = prepare_run(run_id, data, title, pictures)
        with self._lock:
            self._runs.pop(run_id, None)
            self._runs[run_id] = run
            while len(self._runs) > MAX_RUNS:
                self._runs.popitem(last=False)
            views = list(self._views.values())
        for view in views:
            view.refresh_runs()
        return RUN_PATH_PREFIX + urllib.parse.quote(run_id, safe="")

    def close(self, run_id: str) -> None:
        """Forget a run; tabs showing it are cleared."""
        with self._lock:
            self._runs.pop(run_id, None)
            views = list(self._views.values())
        for view in views:
            view.refresh_runs()

    def runs(self) -> dict[str, ReplayRun]:
        """Loaded runs by id (a copy)."""
        with self._lock:
            return dict(self._runs)

    def has_run(self, run_id: str) -> bool:
        """Whether a run is loaded."""
        with self._lock:
            return run_id in self._runs

    def url_for(
        self,
        run_id: str | None = None,
        host: str | None = None,
        base: str | None = None,
        t_s: float | None = None,
    ) -> str:
        """Return the page URL that opens a run.

        ``host`` is the name the browser reaches this machine by (default: our bind address,
        or 127.0.0.1 when bound to every interface); ``base`` (``http://name:port``) replaces
        host and port altogether, for a replay published behind another address. ``t_s`` is
        the time (s from the run's start) the tab opens at; it rides in the websocket path's
        query, the only part of the URL the server sees.
        """
        if base:
            page = base.rstrip("/") + "/"
        else:
            h = host or ("127.0.0.1" if self.host in ("0.0.0.0", "::", "") else self.host)
            page = f"http://{h}:{self.port}/"
        if run_id is None:
            return page
        ws = "ws" + page[len("http") :] if page.startswith("http") else page
        run_path = RUN_PATH_PREFIX + urllib.parse.quote(run_id, safe="")
        socket = f"{ws.rstrip('/')}{run_path}"
        if t_s is not None and math.isfinite(t_s):
            # Encoded so that the page's query keeps one parameter, websocket=...
            socket += urllib.parse.quote(f"?t={max(t_s, 0.0):.1f}", safe="")
        return f"{page}?websocket={socket}"

    # --- clients -----------------------------------------------------------------------------

    def _on_connect(self, client: Any) -> None:
        conn = _connection(self._server, client.client_id)
        headers = _request_headers(conn)
        # Checked before the client's scene or run list exists: a refused tab gets neither.
        refusal = "the connection cannot be checked" if headers is None else None
        refusal = refusal or self.gate.refusal(headers or {})
        if refusal is not None:
            self._refuse(conn, refusal)
            return
        path = _request_path(conn)
        wanted = run_id_from_path(path)
        with self._lock:
            run = self._runs.get(wanted) if wanted else None
            if run is None and self._runs:
                run = next(reversed(self._runs.values()))
        start = start_time_from_path(path) if run is not None and run.run_id == wanted else None
        view = ClientView(client, self.runs, run, start_s=start or 0.0)
        if wanted and (run is None or run.run_id != wanted):
            client.add_notification(
                title="Run not loaded",
                body=f"run {wanted!r} is not loaded in this replay server; showing another",
                color="yellow",
            )
        with self._lock:
            self._views[client.client_id] = view

    def _refuse(self, conn: Any, reason: str) -> None:
        """Close a refused client's websocket (policy violation) with the reason."""
        loop = getattr(self._server._websock_server, "_background_event_loop", None)
        if conn is None or loop is None:
            return
        asyncio.run_coroutine_threadsafe(conn.close(code=1008, reason=reason[:120]), loop)

    def _on_disconnect(self, client: Any) -> None:
        with self._lock:
            self._views.pop(client.client_id, None)

    def views(self) -> dict[int, ClientView]:
        """Connected clients' views by client id (a copy)."""
        with self._lock:
            return dict(self._views)

    def wait_for_clients(self, count: int, timeout_s: float = 10.0) -> list[ClientView]:
        """Block until at least ``count`` clients are connected and set up; return their views."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            views = self.views()
            if len(views) >= count:
                return [views[k] for k in sorted(views)]
            time.sleep(0.02)
        raise TimeoutError(f"{count} replay client(s) did not connect within {timeout_s} s")

    def _play_loop(self) -> None:
        last = time.monotonic()
        while not self._stop.wait(1.0 / PLAY_RATE_HZ):
            now = time.monotonic()
            dt, last = now - last, now
            for view in self.views().values():
                try:
                    view.tick(dt)
                except Exception:  # a tab that went away mid-tick must not stop the clock
                    continue

    # --- lifecycle ---------------------------------------------------------------------------

    @property
    def viser(self) -> viser.ViserServer:
        """The underlying viser server."""
        return self._server

    def flush(self) -> None:
        """Push queued messages to the browsers now."""
        self._server.flush()

    def stop(self) -> None:
        """Stop the play clock and the viser server."""
        self._stop.set()
        self._clock.join(timeout=2.0)
        self._server.stop()
