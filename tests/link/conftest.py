"""Fixtures of the link tests: MAVSDK's vehicle side, fresh for each test."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from peers import MavsdkVehicle, mavsdk_vehicle


@pytest.fixture
def vehicle() -> Iterator[MavsdkVehicle]:
    """MAVSDK's vehicle side on a free UDP port for the length of the test."""
    with mavsdk_vehicle() as v:
        yield v
