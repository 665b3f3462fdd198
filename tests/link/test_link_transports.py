"""The link over TCP and over a serial line, against MAVSDK's vehicle side on the other end.

UDP is what the other link tests use; a field team's telemetry radio is a serial device (a USB
radio at 57600 baud) and a companion computer or mavlink-router is often a TCP server. Here
MAVSDK listens on TCP (``tcpin://``) or opens one end of a pseudo-terminal pair as a serial port
(``serial://``), and our link opens the other (``tcp:HOST:PORT``, ``/dev/pts/N,57600``), as a
person types it. Transfers must come back equal; a link that drops must show as lost and come
back by itself.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import pytest
from peers import (
    LISTS,
    MavsdkVehicle,
    SerialPair,
    assert_lists_equal,
    free_udp_port,
    mavsdk_vehicle,
    round_trip,
)

from weed_core.link import LinkError, Timing, check_endpoint
from weed_core.link.session import LOST_AFTER_S, LinkSession

FAST = Timing(timeout_s=0.4, retries=4)
# the session's thread must not die of a dropped link, closing included
pytestmark = pytest.mark.filterwarnings("error::pytest.PytestUnhandledThreadExceptionWarning")


@dataclass
class _Direct:
    """An endpoint with nothing between us and the vehicle (round_trip closes what it is given)."""

    endpoint: str
    closers: list[Callable[[], None]] = field(default_factory=list)

    def close(self) -> None:
        for close in self.closers:
            close()


def _until(check: Callable[[], bool], timeout_s: float, what: str) -> None:
    deadline = time.monotonic() + timeout_s
    while not check():
        assert time.monotonic() < deadline, what
        time.sleep(0.05)


@pytest.fixture
def serial() -> Iterator[SerialPair]:
    pair = SerialPair()
    try:
        yield pair
    finally:
        pair.close()


def _stored(vehicle: MavsdkVehicle) -> list[tuple[str, int]]:
    deadline = time.monotonic() + 5
    while len(vehicle.incoming) < len(LISTS) and time.monotonic() < deadline:
        time.sleep(0.05)
    return [(result, len(items)) for result, items in vehicle.incoming]


def _check_stored(vehicle: MavsdkVehicle, up: object) -> None:
    plan = up.plan  # type: ignore[attr-defined]
    assert _stored(vehicle) == [("SUCCESS", len(plan.of(name))) for name in LISTS]


def test_upload_then_download_over_tcp_is_equal() -> None:
    tcp = free_udp_port()  # a port free for UDP now is as good a guess for TCP on loopback
    with mavsdk_vehicle(listen=f"tcpin://127.0.0.1:{tcp}") as vehicle:
        up, down = round_trip(_Direct(f"tcp:127.0.0.1:{tcp}"), FAST)
        _check_stored(vehicle, up)
    assert_lists_equal(down, up)


def test_upload_then_download_over_a_serial_line_is_equal(serial: SerialPair) -> None:
    with mavsdk_vehicle(listen=f"serial://{serial.a}:57600") as vehicle:
        up, down = round_trip(_Direct(f"{serial.b},57600"), FAST)
        _check_stored(vehicle, up)
    assert_lists_equal(down, up)
    assert serial.carried > 1000  # the bytes did go through the line


@pytest.mark.slow
def test_a_serial_link_unplugged_is_lost_and_found_again(serial: SerialPair) -> None:
    with mavsdk_vehicle(listen=f"serial://{serial.a}:57600"):
        session = LinkSession(f"{serial.b},57600")
        try:
            _until(lambda: session.status == "connected", 15, "MAVSDK's heartbeat on the line")
            serial.unplug()
            _until(lambda: session.status == "lost", LOST_AFTER_S + 5, "lost when unplugged")
            serial.plug()
            _until(lambda: session.status == "connected", 15, "connected when plugged back")
            kinds = [e["kind"] for e in session.events]
            assert kinds.count("connected") == 2 and "lost" in kinds, kinds
        finally:
            session.close()


@pytest.mark.slow
def test_a_tcp_vehicle_that_restarts_is_lost_and_found_again() -> None:
    tcp = free_udp_port()
    listen = f"tcpin://127.0.0.1:{tcp}"
    with mavsdk_vehicle(listen=listen):
        session = LinkSession(f"tcp:127.0.0.1:{tcp}")
        _until(lambda: session.status == "connected", 15, "MAVSDK's heartbeat over TCP")
    try:
        _until(lambda: session.status == "lost", LOST_AFTER_S + 5, "lost when the server went")
        with mavsdk_vehicle(listen=listen):
            _until(lambda: session.status == "connected", 20, "connected when it came back")
        kinds = [e["kind"] for e in session.events]
        assert kinds.count("connected") == 2 and "lost" in kinds, kinds
    finally:
        session.close()


@pytest.mark.parametrize(
    ("endpoint", "why"),
    [
        ("/dev/../etc/passwd,57600", "a serial device path stays under /dev"),
        ("/dev/ttyNOPE,57600", "no device /dev/ttyNOPE: No such file or directory"),
        ("/dev/shm,57600", "/dev/shm is not a serial \\(character\\) device"),
    ],
)
def test_a_serial_endpoint_that_is_no_serial_device_is_refused_unopened(
    endpoint: str, why: str
) -> None:
    """pyserial opens a path read-write before it finds it is no terminal: refuse it first."""
    with pytest.raises(LinkError, match=why):
        check_endpoint(endpoint)


def test_a_pseudo_terminal_passes_as_a_serial_device(serial: SerialPair) -> None:
    assert check_endpoint(f"{serial.a},57600") == f"{serial.a},57600"
