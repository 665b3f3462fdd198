"""The private parts of other packages this project relies on, each checked where it is used.

pyproject.toml pins uvicorn, Starlette and viser below their next minor release; when a new
release is allowed, these tests say what it changed before the product breaks in a way that
is hard to see (a slow client never dropped, a Range answered as text, a replay tab that
shows the wrong run or that nobody checks).
"""

from __future__ import annotations

import asyncio
import threading
import time
from typing import Any

import pytest

UPGRADE = "; update the code that uses it, then the pin in pyproject.toml"


def _uvicorn_protocol() -> tuple[Any, Any]:
    """A real uvicorn httptools protocol on a real (unused) event loop, with a fake transport."""
    from uvicorn.config import Config
    from uvicorn.protocols.http.httptools_impl import HttpToolsProtocol
    from uvicorn.server import ServerState

    async def app(scope: Any, receive: Any, send: Any) -> None:  # pragma: no cover - not run
        return None

    config = Config(app=app, http="httptools", log_config=None)
    config.load()
    loop = asyncio.new_event_loop()

    class Transport(asyncio.Transport):
        def get_extra_info(self, name: str, default: Any = None) -> Any:
            return ("127.0.0.1", 5000) if name in ("peername", "sockname") else default

        def is_closing(self) -> bool:
            return False

        def write(self, data: Any) -> None:
            pass

    protocol = HttpToolsProtocol(
        config=config, server_state=ServerState(), app_state={}, _loop=loop
    )
    protocol.connection_made(Transport())
    return protocol, loop


def _check_uvicorn_protocol() -> None:
    from uvicorn.protocols.http.httptools_impl import HttpToolsProtocol

    hooks = (
        "connection_made",
        "connection_lost",
        "on_message_begin",
        "on_headers_complete",
        "on_body",
        "on_message_complete",
        "on_response_complete",
    )
    for name in hooks:
        assert callable(getattr(HttpToolsProtocol, name, None)), (
            f"uvicorn's HttpToolsProtocol no longer has {name}(), which app/slowclients.py "
            f"overrides{UPGRADE}"
        )
    protocol, loop = _uvicorn_protocol()
    try:
        for attribute in ("timeout_keep_alive", "loop", "transport", "logger", "flow", "cycle"):
            assert hasattr(protocol, attribute), (
                f"uvicorn's HttpToolsProtocol no longer sets self.{attribute}, which "
                f"app/slowclients.py reads{UPGRADE}"
            )
        assert isinstance(protocol.flow.read_paused, bool), (
            f"uvicorn's FlowControl no longer has read_paused (app/slowclients.py){UPGRADE}"
        )
        protocol.data_received(b"GET / HTTP/1.1\r\nHost: x\r\n\r\n")
        assert protocol.cycle is not None and protocol.cycle.response_complete is False, (
            f"uvicorn's request cycle no longer has response_complete (app/slowclients.py){UPGRADE}"
        )
    finally:
        pending = asyncio.all_tasks(loop)  # the request's app task, never meant to run
        for task in pending:
            task.cancel()
        loop.run_until_complete(asyncio.gather(*pending, return_exceptions=True))
        loop.close()


def test_uvicorn_httptools_protocol_has_what_slowclients_overrides_and_reads() -> None:
    # In a thread of its own: the protocol needs an event loop of its own, and the browser
    # tests' Playwright leaves one running in the main thread.
    failure: list[BaseException] = []

    def run() -> None:
        try:
            _check_uvicorn_protocol()
        except BaseException as exc:  # re-raised in the test's own thread
            failure.append(exc)

    thread = threading.Thread(target=run)
    thread.start()
    thread.join(timeout=60)
    if failure:
        raise failure[0]


def test_starlette_file_response_parses_ranges_as_the_tiles_route_expects() -> None:
    from starlette.responses import FileResponse, MalformedRangeHeader, RangeNotSatisfiable

    parse = getattr(FileResponse, "_parse_range_header", None)
    assert parse is not None, (
        f"Starlette's FileResponse no longer has _parse_range_header, which "
        f"app/routers/tiles.py calls to answer a bad Range in the error shape{UPGRADE}"
    )
    assert list(parse("bytes=0-9", 100)) == [(0, 10)], (
        f"Starlette's range parser changed its answer (app/routers/tiles.py){UPGRADE}"
    )
    with pytest.raises(MalformedRangeHeader):
        parse("bytes=x", 100)
    with pytest.raises(RangeNotSatisfiable):
        parse("bytes=200-300", 100)


def test_viser_exposes_the_connection_the_replay_reads_and_closes() -> None:
    import viser
    from viser import _messages

    from app.replay.headless import HeadlessClient

    for name in ("ViewerCameraMessage", "GuiUpdateMessage", "Message"):
        assert hasattr(_messages, name), (
            f"viser._messages no longer has {name} (app/replay/headless.py){UPGRADE}"
        )
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        ws = getattr(server, "_websock_server", None)
        assert ws is not None and isinstance(getattr(ws, "_live_connections", None), dict), (
            f"viser no longer keeps _websock_server._live_connections, which "
            f"app/replay/server.py reads for each tab's path and headers{UPGRADE}"
        )
        assert getattr(ws, "_background_event_loop", None) is not None, (
            f"viser no longer keeps _websock_server._background_event_loop, on which "
            f"app/replay/server.py closes a refused tab{UPGRADE}"
        )
        client = HeadlessClient(
            f"ws://127.0.0.1:{server.get_port()}/run/x?t=1", {"Origin": "http://o.example"}
        )
        try:
            deadline = time.monotonic() + 10
            while not ws._live_connections and time.monotonic() < deadline:
                time.sleep(0.02)
            assert ws._live_connections, f"viser registered no live connection{UPGRADE}"
            (conn,) = ws._live_connections.values()
            assert conn.request.path == "/run/x?t=1", (
                f"viser's connection no longer carries the websocket request path{UPGRADE}"
            )
            assert conn.request.headers.get("origin") == "http://o.example", (
                f"viser's connection no longer carries the handshake headers{UPGRADE}"
            )
            assert asyncio.iscoroutinefunction(conn.close), (
                f"viser's connection can no longer be closed as a websockets one{UPGRADE}"
            )
        finally:
            client.close()
    finally:
        server.stop()


def test_mcap_ros2_still_parses_schemas_the_way_the_message_guard_walks_them() -> None:
    from mcap_ros2 import _dynamic

    for name in ("_for_each_msgdef", "TimeDefinition"):
        assert hasattr(_dynamic, name), (
            f"mcap_ros2._dynamic no longer has {name}, which weed_core/runlog/foreign/"
            f"cdrguard.py uses to walk a message before it is decoded{UPGRADE}"
        )
    from weed_core.runlog.foreign.cdrguard import _definitions

    defs = _definitions("geometry_msgs/Point", "float64 x\nfloat64 y\nfloat64 z\n")
    spec = defs.get("geometry_msgs/Point")
    fields = getattr(spec, "fields", None)
    assert fields is not None and [f.name for f in fields] == ["x", "y", "z"], (
        f"mcap_ros2's parsed message specification changed shape (cdrguard.py){UPGRADE}"
    )
