"""A live link session against MAVSDK's vehicle side: found, lost, found again; hostile peers."""

from __future__ import annotations

import time
import tracemalloc
from collections.abc import Callable

import pytest
from mission_samples import rich_mission
from peers import HostilePeer, free_udp_port, mavsdk_vehicle

from weed_core.link import LinkError, upload_to
from weed_core.link.session import LOST_AFTER_S, LinkSession


def _until(check: Callable[[], bool], timeout_s: float, what: str) -> None:
    deadline = time.monotonic() + timeout_s
    while not check():
        assert time.monotonic() < deadline, what
        time.sleep(0.05)


@pytest.mark.slow
def test_a_vehicle_that_goes_away_is_lost_and_found_again_on_the_same_link() -> None:
    port = free_udp_port()
    session = LinkSession(f"udpout:127.0.0.1:{port}")
    try:
        with mavsdk_vehicle(port):
            _until(lambda: session.status == "connected", 15, "MAVSDK's heartbeat")
            assert session.vehicle is not None and session.vehicle.system == 1
            done = session.submit(lambda p, v: upload_to(p, v, rich_mission())).result(30)
            assert done.plan.mission
        t_gone = time.monotonic()
        _until(lambda: session.status == "lost", LOST_AFTER_S + 5, "lost without heartbeats")
        assert time.monotonic() - t_gone >= LOST_AFTER_S - 1.1  # not before its time
        assert session.view()["reconnecting"] is True
        with pytest.raises(LinkError, match="the link is lost"):
            session.command("arm")
        with mavsdk_vehicle(port):
            _until(lambda: session.status == "connected", 15, "connected again")
        kinds = [e["kind"] for e in session.events]
        assert kinds.count("connected") == 2 and "lost" in kinds
    finally:
        session.close()


def test_garbage_and_absurd_counts_never_block_or_grow_the_session() -> None:
    peer = HostilePeer(count=65535)
    session = LinkSession(peer.endpoint)
    try:
        _until(lambda: session.status == "connected", 10, "the hostile peer's heartbeat")
        tracemalloc.start()
        before = tracemalloc.take_snapshot()
        t0 = time.monotonic()
        from weed_core.link import download_from
        from weed_core.link.transfer import TransferError

        with pytest.raises(TransferError, match="65535"):
            session.submit(lambda p, v: download_from(p, v)).result(10)
        time.sleep(2.0)  # two more seconds of garbage at full speed
        grown = sum(s.size_diff for s in tracemalloc.take_snapshot().compare_to(before, "filename"))
        tracemalloc.stop()
        assert time.monotonic() - t0 < 5
        assert grown < 2_000_000  # bytes: bounded, not a list of 65535 items or of garbage
        assert session.view()["status"] == "connected"
    finally:
        session.close()
        peer.close()
