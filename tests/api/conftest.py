"""Fixtures for the API tests: a real server over real HTTP against a temporary data folder."""

from __future__ import annotations

from collections.abc import Iterator

import httpx
import pytest
from api_server import Server, start_server


@pytest.fixture(scope="session")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    """One server for the module's tests, with the example missions loaded."""
    srv = start_server(tmp_path_factory.mktemp("api") / "data")
    yield srv
    srv.stop()


@pytest.fixture
def client(server: Server) -> Iterator[httpx.Client]:
    """A client for the shared server."""
    with server.client() as c:
        yield c
