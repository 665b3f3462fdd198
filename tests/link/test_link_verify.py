"""An upload whose final MISSION_ACK is lost reads the list back: equal passes, anything else fails.

MAVSDK's vehicle side sends a list's ack once; the link losing it would fail an upload the
vehicle holds whole. Against MAVSDK a proxy loses exactly that ack (the read-back finds the list
equal); a crafted vehicle on a fake port shows what MAVSDK cannot be made to do: hold part of
the list, or a different item, or not answer the read-back, each a failure naming the finding.
"""

from __future__ import annotations

import time
from typing import Any

import pytest
from peers import LISTS, DropProxy, MavsdkVehicle, assert_lists_equal, rich_plan, round_trip

from weed_core.link import Timing, TransferError
from weed_core.link.port import Vehicle
from weed_core.link.transfer import upload


@pytest.mark.slow
@pytest.mark.parametrize("kind", LISTS)
def test_a_lost_final_ack_is_verified_by_reading_the_list_back(
    vehicle: MavsdkVehicle, kind: str
) -> None:
    code = LISTS.index(kind)
    proxy = DropProxy(vehicle.port, ("MISSION_ACK", {"mission_type": code, "type": 0}))
    up, down = round_trip(proxy, Timing(timeout_s=0.4, retries=4))
    assert len(proxy.dropped) == 1, proxy.report()
    assert up.verified == (kind,)
    assert up.as_dict()["verified"] == [kind]
    # MAVSDK stored each list once, whole; what it serves is what was sent
    stored = [(r, len(items)) for r, items in vehicle.incoming if r != "BUSY"]
    assert stored == [("SUCCESS", len(up.plan.of(n))) for n in LISTS]  # type: ignore[arg-type]
    assert_lists_equal(down, up, proxy.report)


class _Vehicle:
    """Stores what it is sent; at the mission list's last item it acks nothing, and ``held``:

    'whole': it stored the list (its ack, and a re-ask for the last item sent before it, are
    delivered late: after our read-back); 'short': it lost the last item; 'different': item 3's
    latitude (x) is off by one; 'home': item 0's (ArduPilot's home); 'silent': it does not
    answer the read-back.
    """

    system = 255  # ours, as the port knows it

    def __init__(self, held: str) -> None:
        from pymavlink.dialects.v20 import common

        self.mav = common.MAVLink(None, srcSystem=1, srcComponent=1)
        self.held = held
        self.inbox: list[Any] = []
        self.late: list[Any] = []
        self.count: dict[int, int] = {}
        self.stored: dict[int, list[Any]] = {}
        self.read_back = 0

    def _pack(self, msg: Any) -> list[Any]:
        data = msg.pack(self.mav)
        self.mav.seq = (self.mav.seq + 1) % 256  # as MAVLink.send() counts
        return list(self.mav.parse_buffer(data) or [])

    def _item(self, m: Any) -> list[Any]:
        x = m.x
        if self.held == "different" and m.mission_type == 0 and m.seq == 3:
            x += 1
        if self.held == "home" and m.mission_type == 0 and m.seq == 0:
            x += 12345  # ArduPilot writes its own position into home
        params = (m.param1, m.param2, m.param3, m.param4)
        out = self.mav.mission_item_int_encode(
            255, 190, m.seq, m.frame, m.command, 0, 1, *params, x, m.y, m.z, m.mission_type
        )
        return self._pack(out)

    def send(self, msg: Any) -> None:
        name, kind = msg.get_type(), getattr(msg, "mission_type", 0)
        m = self.mav
        if name == "MISSION_COUNT":
            self.count[kind], self.stored[kind] = msg.count, []
            out = m.mission_request_int_encode(255, 190, 0, kind) if msg.count else None
            self.inbox += self._pack(out or m.mission_ack_encode(255, 190, 0, kind))
        elif name == "MISSION_ITEM_INT":
            got = self.stored[kind]
            last = len(got) == self.count[kind] - 1 and msg.seq == len(got)
            if last and kind == 0:
                if self.held != "short":
                    got.append(msg)
                # sent then, delivered after the read-back (or lost, as the ack is for us)
                self.late += self._pack(m.mission_request_int_encode(255, 190, msg.seq, 0))
                self.late += self._pack(m.mission_ack_encode(255, 190, 0, 0))
                return
            if msg.seq == len(got):
                got.append(msg)
            if len(got) < self.count[kind]:
                self.inbox += self._pack(m.mission_request_int_encode(255, 190, len(got), kind))
            else:
                self.inbox += self._pack(m.mission_ack_encode(255, 190, 0, kind))
        elif name == "MISSION_REQUEST_LIST" and self.held != "silent":
            self.read_back += 1
            self.inbox += self._pack(m.mission_count_encode(255, 190, len(self.stored[kind]), kind))
        elif name == "MISSION_REQUEST_INT":
            self.inbox += self._item(self.stored[kind][msg.seq])
        elif name == "MISSION_ACK" and kind == 0 and msg.type == 0 and self.held == "whole":
            self.inbox += self.late  # our ack ended the read-back; the old ones arrive now
            self.late = []

    def recv(self, timeout_s: float) -> Any | None:
        if self.inbox:
            return self.inbox.pop(0)
        time.sleep(min(timeout_s, 0.01))
        return None


QUICK = Timing(timeout_s=0.2, settle_s=0.3)


def test_a_whole_list_read_back_passes_and_its_late_ack_changes_nothing() -> None:
    port = _Vehicle("whole")
    t0 = time.monotonic()
    progress = upload(port, Vehicle(1, 1, 3, 10), rich_plan(), QUICK)
    assert progress.verified == ["mission"] and port.read_back == 1
    assert progress.sent == {k: len(rich_plan().of(k)) for k in LISTS}  # type: ignore[arg-type]
    # the late re-ask of the last item and the late ack were stale: nothing served again and
    # no reopened list waited on (silence 1.2 s, read-back, settle 0.3 s)
    assert progress.served_again == 0 and port.late == []
    assert time.monotonic() - t0 < 3.5


@pytest.mark.parametrize(
    ("held", "found"),
    [
        ("short", "the vehicle holds 9 item\\(s\\), 10 were sent"),
        ("different", "item 3 differs: x"),
        ("silent", "the read-back failed: the vehicle stopped answering \\(mission list size"),
    ],
)
def test_a_list_read_back_different_fails_naming_what_it_found(held: str, found: str) -> None:
    port = _Vehicle(held)
    assert len(rich_plan().mission) == 10
    with pytest.raises(TransferError, match=f"final MISSION_ACK never came.*{found}"):
        upload(port, Vehicle(1, 1, 3, 10), rich_plan(), QUICK)
    assert 1 not in port.count  # the fence list was not sent after a failed mission list


def test_ardupilots_own_home_in_item_0_does_not_fail_the_read_back() -> None:
    port = _Vehicle("home")
    progress = upload(port, Vehicle(1, 1, 3, 10), rich_plan(), QUICK)  # autopilot 3: ArduPilot
    assert progress.verified == ["mission"]
    with pytest.raises(TransferError, match="item 0 differs: x"):  # PX4 has no home item
        upload(_Vehicle("home"), Vehicle(1, 1, 12, 10), rich_plan(), QUICK)
