"""Fixtures for the API tests: real servers over real HTTP against temporary data folders."""

from __future__ import annotations

from collections.abc import Iterator

import httpx
import pytest
from api_server import Server, serving
from campaign_samples import CAMPAIGN_ENV


@pytest.fixture(scope="session")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    """One server for the module's tests, with the example missions loaded."""
    yield from serving(tmp_path_factory.mktemp("api") / "data")


@pytest.fixture
def client(server: Server) -> Iterator[httpx.Client]:
    """A client for the shared server."""
    with server.client() as c:
        yield c


@pytest.fixture(scope="module")
def campaign_env() -> dict[str, str]:
    """The environment of the module's campaign server; a module overrides it to change limits."""
    return dict(CAMPAIGN_ENV)


@pytest.fixture(scope="module")
def campaign_server(
    tmp_path_factory: pytest.TempPathFactory, campaign_env: dict[str, str]
) -> Iterator[Server]:
    """A server of the module's own for campaigns, without the example missions."""
    yield from serving(tmp_path_factory.mktemp("campaigns") / "data", campaign_env)


@pytest.fixture
def campaign_client(campaign_server: Server) -> Iterator[httpx.Client]:
    """A client for the module's campaign server."""
    with campaign_server.client() as c:
        yield c
