"""What the access guard (app/guard.py) costs per request, in process, next to a cached read.

The guard runs in front of :mod:`app.hotreads`, whose cached answers take a few microseconds,
so its own cost matters. This times ``Guard.__call__`` around an app that answers nothing,
for the request kinds a deployment sees: access off (loopback), a bearer token, a session
cookie, a browser POST with its Origin, and a refused request (bad Host).

Usage: ``python bench/bench_guard.py [--n N]``; prints microseconds per request (best and
median of five runs).
"""

from __future__ import annotations

import argparse
import asyncio
import tempfile
import time
from pathlib import Path
from typing import Any

from pydantic import SecretStr

from app.access import PLANNER, resolve_access
from app.guard import Guard
from app.settings import Settings

TOKEN = "bench-token-" + "b" * 32


def _scope(method: str, headers: list[tuple[bytes, bytes]]) -> dict[str, Any]:
    browser = [
        (b"user-agent", b"Mozilla/5.0 (X11; Linux x86_64) Chrome/131.0"),
        (b"accept", b"application/json"),
        (b"accept-encoding", b"gzip, deflate, br"),
        (b"connection", b"keep-alive"),
    ]
    return {
        "type": "http",
        "method": method,
        "path": "/api/missions",
        "query_string": b"",
        "headers": [(b"host", b"127.0.0.1:8000"), *browser, *headers],
    }


async def _time(guard: Guard, scope: dict[str, Any], n: int) -> float:
    async def receive() -> dict[str, Any]:
        return {"type": "http.request", "body": b""}

    async def send(_: Any) -> None:
        return None

    start = time.perf_counter()
    for _ in range(n):
        await guard(dict(scope), receive, send)
    return (time.perf_counter() - start) / n * 1e6


async def _inner(scope: Any, receive: Any, send: Any) -> None:
    return None


def main() -> None:
    """Print the guard's cost per request kind."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=50_000, help="requests per kind")
    n = ap.parse_args().n
    with tempfile.TemporaryDirectory() as tmp:
        off = Guard(_inner, resolve_access(Settings(data_dir=Path(tmp))))
        access = resolve_access(Settings(data_dir=Path(tmp), auth_token=SecretStr(TOKEN)))
        on = Guard(_inner, access)
        cookie, _ = access.new_session(PLANNER)
        kinds = {
            "no guard (the app alone)": (None, _scope("GET", [])),
            "access off, GET": (off, _scope("GET", [])),
            "bearer token, GET": (
                on,
                _scope("GET", [(b"authorization", f"Bearer {TOKEN}".encode())]),
            ),
            "session cookie, GET": (
                on,
                _scope("GET", [(b"cookie", f"weed_session={cookie}".encode())]),
            ),
            "session cookie, POST + Origin": (
                on,
                _scope(
                    "POST",
                    [
                        (b"cookie", f"weed_session={cookie}".encode()),
                        (b"origin", b"http://127.0.0.1:8000"),
                    ],
                ),
            ),
            "refused: unknown Host": (
                on,
                {**_scope("GET", []), "headers": [(b"host", b"evil.example")]},
            ),
        }
        for name, (guard, scope) in kinds.items():
            # The best of five: on a shared machine the others' load only ever adds time.
            runs = [
                asyncio.run(_time_plain(scope, n) if guard is None else _time(guard, scope, n))
                for _ in range(5)
            ]
            print(f"{name:32s} {min(runs):6.2f} us/request (median {sorted(runs)[2]:.2f})")


async def _time_plain(scope: dict[str, Any], n: int) -> float:
    start = time.perf_counter()
    for _ in range(n):
        await _inner(dict(scope), None, None)
    return (time.perf_counter() - start) / n * 1e6


if __name__ == "__main__":
    main()
