"""Start ``weed serve`` in a subprocess on a free loopback port, for the API tests and the bench."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import httpx

REPO = Path(__file__).resolve().parents[2]


def free_port() -> int:
    """A port nothing listens on now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


@dataclass
class Server:
    """A running ``weed serve``."""

    proc: subprocess.Popen[bytes]
    url: str
    data_dir: Path
    log_path: Path

    def client(self, **kwargs: Any) -> httpx.Client:
        """An HTTP client for this server."""
        return httpx.Client(base_url=self.url, timeout=30.0, **kwargs)

    def stop(self, kill: bool = False) -> None:
        """Stop the server (SIGKILL when ``kill``, as a crash would)."""
        if self.proc.poll() is None:
            if kill:
                self.proc.kill()
            else:
                self.proc.terminate()
            try:
                self.proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=10)

    def log(self) -> str:
        """What the server printed."""
        return self.log_path.read_text(errors="replace")


def start_server(
    data_dir: Path, env: dict[str, str] | None = None, args: Sequence[str] = ()
) -> Server:
    """Start ``weed serve`` against ``data_dir`` (plus ``args``); wait until /api/health answers."""
    port = free_port()
    # The server makes the data folder itself (owner-only); the log goes beside it.
    data_dir.parent.mkdir(parents=True, exist_ok=True)
    log_path = data_dir.parent / f"server-{port}.log"
    # A port of its own for the 3D replay too, so servers started side by side do not clash.
    full_env = {
        **os.environ,
        "WEED_WORKERS": "2",
        "WEED_REPLAY_PORT": str(free_port()),
        **(env or {}),
    }
    weed = Path(sys.executable).with_name("weed")
    with log_path.open("wb") as out:
        proc = subprocess.Popen(
            [str(weed), "serve", "--port", str(port), "--data", str(data_dir), *args],
            stdout=out,
            stderr=subprocess.STDOUT,
            env=full_env,
            cwd=REPO,
        )
    server = Server(proc, f"http://127.0.0.1:{port}", data_dir, log_path)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"weed serve exited early:\n{server.log()}")
        try:
            if httpx.get(f"{server.url}/api/health", timeout=2).status_code == 200:
                return server
        except httpx.HTTPError:
            pass
        time.sleep(0.1)
    server.stop(kill=True)
    raise RuntimeError(f"weed serve did not come up:\n{server.log()}")


def serving(
    data_dir: Path, env: dict[str, str] | None = None, args: Sequence[str] = ()
) -> Iterator[Server]:
    """Start a server for a fixture to ``yield from``; stop it when the fixture is torn down."""
    server = start_server(data_dir, env, args)
    try:
        yield server
    finally:
        server.stop()
