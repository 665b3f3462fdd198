"""The mission protocol's vehicle side, for our simulated rover: store uploads, serve downloads.

A state machine fed one message at a time (and polled for timeouts) by the rover's I/O thread,
so it never blocks. Like ArduPilot it holds at most ``capacity`` items per list and answers a
longer MISSION_COUNT with MAV_MISSION_NO_SPACE before storing anything; a ground station that
stops sending items is asked again after the protocol's timeout and dropped after its retries.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Final

from weed_core.link.items import WireItem
from weed_core.link.transfer import Timing, wire_of

ACCEPTED: Final = 0
ERROR: Final = 1
NO_SPACE: Final = 4
INVALID_SEQUENCE: Final = 13
CAPACITY: Final = 724  # items: ArduPilot's mission storage on a Pixhawk (FMUv2/v3)


def _mav() -> Any:
    from pymavlink import mavutil

    return mavutil.mavlink


@dataclass
class _Receiving:
    kind: int
    count: int
    peer: tuple[int, int]
    items: list[WireItem] = field(default_factory=list)
    deadline: float = 0.0
    tries: int = 0


class MissionServer:
    """Hold the three lists and answer the mission protocol for them.

    ``send(msg)`` sends a message to the ground stations; ``on_stored(kind, items)`` is called
    once a whole list has been uploaded and acknowledged.
    """

    def __init__(
        self,
        system: int,
        send: Callable[[Any], None],
        on_stored: Callable[[int, tuple[WireItem, ...]], None],
        capacity: int = CAPACITY,
        timing: Timing | None = None,
    ) -> None:
        self.system = system
        self.send = send
        self.on_stored = on_stored
        self.capacity = capacity
        self.timing = timing or Timing()
        self.lists: dict[int, tuple[WireItem, ...]] = {0: (), 1: (), 2: ()}
        self.rx: _Receiving | None = None

    def _ack(self, peer: tuple[int, int], result: int, kind: int) -> None:
        self.send(_mav().MAVLink_mission_ack_message(peer[0], peer[1], result, kind))

    def _request(self) -> None:
        rx = self.rx
        assert rx is not None
        seq = len(rx.items)
        self.send(_mav().MAVLink_mission_request_int_message(*rx.peer, seq, rx.kind))
        rx.deadline = time.monotonic() + self.timing.timeout_s

    def handle(self, msg: Any) -> None:
        """Take one message from a ground station (others are ignored)."""
        name = msg.get_type()
        if not name.startswith("MISSION_") or getattr(msg, "target_system", 0) not in (
            0,
            self.system,
        ):
            return
        peer = (msg.get_srcSystem(), msg.get_srcComponent())
        kind = int(getattr(msg, "mission_type", 0))
        if kind not in self.lists:
            self._ack(peer, ERROR, kind)  # MAV_MISSION_TYPE_ALL and unknown types
            return
        if name == "MISSION_COUNT":
            self._count(peer, kind, int(msg.count))
        elif name in ("MISSION_ITEM_INT", "MISSION_ITEM"):
            self._item(peer, kind, msg)
        elif name == "MISSION_REQUEST_LIST":
            self.send(_mav().MAVLink_mission_count_message(*peer, len(self.lists[kind]), kind))
        elif name in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
            self._serve(peer, kind, int(msg.seq), legacy=name == "MISSION_REQUEST")
        elif name == "MISSION_CLEAR_ALL":
            self.lists[kind] = ()
            self.on_stored(kind, ())
            self._ack(peer, ACCEPTED, kind)

    def _count(self, peer: tuple[int, int], kind: int, count: int) -> None:
        if count > self.capacity:
            self.rx = None
            self._ack(peer, NO_SPACE, kind)
            return
        if count == 0:
            self.rx = None
            self.lists[kind] = ()
            self.on_stored(kind, ())
            self._ack(peer, ACCEPTED, kind)
            return
        self.rx = _Receiving(kind, count, peer)
        self._request()

    def _item(self, peer: tuple[int, int], kind: int, msg: Any) -> None:
        rx = self.rx
        if rx is None or rx.peer != peer or rx.kind != kind:
            return
        seq = int(msg.seq)
        if seq != len(rx.items):
            return  # a repeat or a late answer: ask again at the timeout
        rx.items.append(wire_of(msg, seq, kind))
        rx.tries = 0
        if len(rx.items) < rx.count:
            self._request()
            return
        self.rx = None
        stored = tuple(rx.items)
        self.lists[kind] = stored
        self._ack(peer, ACCEPTED, kind)
        self.on_stored(kind, stored)

    def _serve(self, peer: tuple[int, int], kind: int, seq: int, legacy: bool) -> None:
        items = self.lists[kind]
        if not 0 <= seq < len(items):
            self._ack(peer, INVALID_SEQUENCE, kind)
            return
        it = items[seq]
        mav = _mav()
        args = (*peer, seq, it.frame, it.command, 0, it.autocontinue, *it.params)
        if legacy:
            self.send(mav.MAVLink_mission_item_message(*args, it.x / 1e7, it.y / 1e7, it.z, kind))
        else:
            self.send(mav.MAVLink_mission_item_int_message(*args, it.x, it.y, it.z, kind))

    def poll(self) -> None:
        """Ask again for an item the ground station has not sent; give up after the retries."""
        rx = self.rx
        if rx is None or time.monotonic() < rx.deadline:
            return
        rx.tries += 1
        if rx.tries > self.timing.retries:
            self.rx = None
            self._ack(rx.peer, ERROR, rx.kind)
            return
        self._request()
