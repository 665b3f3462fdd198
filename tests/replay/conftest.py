"""Fixtures: synthetic runs and a live replay server on an ephemeral loopback port."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from app.replay.demo import demo_run
from app.replay.server import ReplayServer
from weed_core.runlog.data import RunData


@pytest.fixture(scope="session")
def square_run() -> RunData:
    """Two minutes of the synthetic square (40 m side, 10 Hz states)."""
    return demo_run(120.0)


@pytest.fixture(scope="session")
def small_run() -> RunData:
    """One minute of a smaller square (20 m side)."""
    return demo_run(60.0, side_m=20.0)


@pytest.fixture
def server() -> Iterator[ReplayServer]:
    """A replay server on an ephemeral loopback port, stopped afterwards."""
    srv = ReplayServer(host="127.0.0.1", port=0)
    try:
        yield srv
    finally:
        srv.stop()
