"""The access log: uvicorn's lines, written in batches (app.accesslog)."""

from __future__ import annotations

import asyncio
import io
import logging
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import TypeVar

import httpx
from api_server import Server
from uvicorn.logging import AccessFormatter

from app.accesslog import BufferedAccessHandler

ARGS = [
    ("127.0.0.1:5000", "GET", "/api/missions", "1.1", 200),
    ("127.0.0.1:5001", "PUT", "/api/missions/abc?x=1", "1.1", 412),
    ("127.0.0.1:5002", "GET", "/odd", "1.0", 599),
]


T = TypeVar("T")


def _in_own_thread(fn: Callable[[], T]) -> T:
    """Run ``fn`` in a thread of its own, where no event loop runs unless ``fn`` starts one.

    Playwright's sync API (the browser tests' session fixture) keeps an event loop running in
    the main thread once it has started, which would change what these tests observe.
    """
    with ThreadPoolExecutor(1) as pool:
        return pool.submit(fn).result()


def _record(args: tuple[object, ...]) -> logging.LogRecord:
    return logging.LogRecord(
        "uvicorn.access", logging.INFO, __file__, 1, '%s - "%s %s HTTP/%s" %d', args, None
    )


def test_lines_are_uvicorns_plain_lines() -> None:
    uvicorns = AccessFormatter(
        '%(levelprefix)s %(client_addr)s - "%(request_line)s" %(status_code)s', use_colors=False
    )
    out = io.StringIO()
    handler = BufferedAccessHandler(out)

    def log_all() -> None:
        for args in ARGS:
            handler.handle(_record(args))  # no event loop: written at once

    _in_own_thread(log_all)
    assert out.getvalue() == "".join(uvicorns.format(_record(a)) + "\n" for a in ARGS)


def test_lines_on_an_event_loop_wait_for_the_batch() -> None:
    out = io.StringIO()
    handler = BufferedAccessHandler(out, flush_interval_s=0.05)

    async def log_some() -> tuple[str, str]:
        for args in ARGS:
            handler.handle(_record(args))
        before = out.getvalue()
        await asyncio.sleep(0.2)
        return before, out.getvalue()

    before, after = _in_own_thread(lambda: asyncio.run(log_some()))
    assert before == ""
    assert after.count("\n") == len(ARGS) and '"GET /api/missions HTTP/1.1" 200 OK' in after


def test_a_full_batch_is_written_without_waiting() -> None:
    out = io.StringIO()
    handler = BufferedAccessHandler(out, flush_interval_s=60, max_lines=2)

    async def log_two() -> str:
        handler.handle(_record(ARGS[0]))
        handler.handle(_record(ARGS[1]))
        return out.getvalue()

    assert _in_own_thread(lambda: asyncio.run(log_two())).count("\n") == 2


def test_the_server_logs_each_request(server: Server, client: httpx.Client) -> None:
    path = f"/api/missions?access-log-test={time.monotonic_ns()}"
    assert client.get(path).status_code == 200
    line = f'"GET {path} HTTP/1.1" 200 OK'
    deadline = time.monotonic() + 10
    while line not in server.log() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert line in server.log()
