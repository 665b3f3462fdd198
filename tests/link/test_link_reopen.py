"""A vehicle that starts a finished list over, crafted message by message on a fake port.

What MAVSDK shows in ``test_link_late_count.py`` (a reopened list answered to the end), and what
it cannot be made to do: a reopened list it does not finish must fail the upload, never pass as
a success, and a request it sent before its ack (arriving after it) must not count as a reopen.
"""

from __future__ import annotations

import time
from typing import Any

import pytest
from peers import LISTS, rich_plan

from weed_core.link import Timing, TransferError
from weed_core.link.port import Vehicle
from weed_core.link.reopen import Order
from weed_core.link.transfer import upload

QUICK = Timing(timeout_s=0.2, settle_s=0.3)  # a reopened list's patience: 6 x 0.2 s
RALLY = 2


class _Vehicle:
    """Stores what it is sent and acks each list; after the rally list's ack, ``then``:

    'finish': a late copy of our count reopened the list; it asks for it all again and acks.
    'silent': reopened, it asks for item 0 and never speaks again.
    'error': reopened, it answers the item with MAV_MISSION_ERROR.
    'stale': not reopened; a request it sent before its ack reaches us after it.
    """

    system = 255  # ours, as the port knows it

    def __init__(self, then: str) -> None:
        from pymavlink.dialects.v20 import common

        self.mav = common.MAVLink(None, srcSystem=1, srcComponent=1)
        self.then = then
        self.inbox: list[Any] = []
        self.count: dict[int, int] = {}
        self.stored: dict[int, list[int]] = {}
        self.reopened = False
        self.items_after_ack = 0

    def _pack(self, msg: Any) -> list[Any]:
        # through the codec: what we read carries the vehicle's ids and sequence numbers
        data = msg.pack(self.mav)
        self.mav.seq = (self.mav.seq + 1) % 256  # as MAVLink.send() counts
        return list(self.mav.parse_buffer(data) or [])

    def _request(self, seq: int, kind: int) -> list[Any]:
        return self._pack(self.mav.mission_request_int_encode(255, 190, seq, kind))

    def _ack(self, result: int, kind: int) -> list[Any]:
        return self._pack(self.mav.mission_ack_encode(255, 190, result, kind))

    def send(self, msg: Any) -> None:
        name, kind = msg.get_type(), getattr(msg, "mission_type", 0)
        if name == "MISSION_COUNT":
            self.count[kind], self.stored[kind] = msg.count, []
            self.inbox += self._request(0, kind) if msg.count else self._ack(0, kind)
        elif name == "MISSION_ITEM_INT":
            got = self.stored[kind]
            if kind == RALLY and self.count[kind] == len(got):
                self.items_after_ack += 1  # the list is whole: nobody asked for this one
            if self.reopened and kind == RALLY and self.then in ("silent", "error"):
                self.inbox += self._ack(1, kind) if self.then == "error" else []
                return
            if msg.seq == len(got):
                got.append(msg.seq)
            if len(got) < self.count[kind]:
                self.inbox += self._request(len(got), kind)
            elif kind == RALLY and not self.reopened and self.then == "stale":
                early = self._request(len(got) - 1, kind)  # sent before the ack ...
                self.inbox += self._ack(0, kind) + early  # ... arrives after it
            else:
                self.inbox += self._ack(0, kind)
                if kind == RALLY and not self.reopened and self.then != "stale":
                    self.reopened, self.stored[kind] = True, []
                    self.inbox += self._request(0, kind)

    def recv(self, timeout_s: float) -> Any | None:
        if self.inbox:
            return self.inbox.pop(0)
        time.sleep(min(timeout_s, 0.01))
        return None


def test_an_upload_serves_a_reopened_list_to_the_end() -> None:
    port = _Vehicle("finish")
    progress = upload(port, Vehicle(1, 1, 3, 10), rich_plan(), QUICK)
    assert port.reopened and len(port.stored[RALLY]) == len(rich_plan().rally)
    assert progress.served_again == len(rich_plan().rally)
    assert progress.sent == {k: len(rich_plan().of(k)) for k in LISTS}  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("then", "message"),
    [("silent", "did not finish it"), ("error", "MAV_MISSION_ERROR")],
)
def test_a_reopened_list_the_vehicle_does_not_finish_fails_the_upload(
    then: str, message: str
) -> None:
    port = _Vehicle(then)
    t0 = time.monotonic()
    with pytest.raises(TransferError, match=f"started its rally list over.*{message}"):
        upload(port, Vehicle(1, 1, 3, 10), rich_plan(), QUICK)
    assert port.reopened
    assert time.monotonic() - t0 < 5


def test_a_request_sent_before_the_ack_does_not_reopen_the_list() -> None:
    port = _Vehicle("stale")
    t0 = time.monotonic()
    progress = upload(port, Vehicle(1, 1, 3, 10), rich_plan(), QUICK)
    # answered by nothing and waited on by nothing: the settle's quiet 0.3 s, not the 1.2 s a
    # reopened list is given
    assert progress.served_again == 0 and port.items_after_ack == 0
    assert time.monotonic() - t0 < 1.0


class _Seq:
    def __init__(self, seq: int) -> None:
        self.seq = seq

    def get_seq(self) -> int:
        return self.seq


def test_the_vehicles_order_survives_the_wrap_and_places_late_messages_before() -> None:
    order = Order()
    stamps = [order.stamp(_Seq(s)) for s in (250, 253, 251, 2, 255, 7, 130)]
    # 251 and 255 came late (sent before the one ahead of them); 2 and 7 follow 255 over the wrap
    assert stamps == [250, 253, 251, 258, 255, 263, 386]
