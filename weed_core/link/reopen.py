"""An upload's finished lists, answered again when the vehicle starts one over.

A MISSION_COUNT we resent (the vehicle's request was still on its way) can reach the vehicle
after that list's last item when the link reorders or repeats packets. The vehicle takes it as
a new upload of the list and asks for item 0 again; left unanswered it gives up, and what it
holds then is up to it: MAVSDK's MissionRawServer keeps what the new transfer got, an empty
list, while the upload would have said it succeeded (issue 23's lost rally list). So an upload
answers requests for the lists it has finished with the same items until the vehicle acks the
list again, and after the last list listens ``Timing.settle_s`` longer for such a request; a
reopened list the vehicle does not ack whole fails the upload.

Which requests are new. Under reordering, a request the vehicle sent *before* it acked the
list (answered already, or by a duplicate item) can arrive after the ack; answering it is
harmless but waiting for its ack would fail an upload that succeeded. MAVLink numbers each
sender's messages (a byte that wraps at 256), so :class:`Order` places every message of the
vehicle in its sending order, and only a request sent after the list's latest ack reopens it.
A copy of the count whose every request the link then loses cannot be seen from here at all;
that one case the protocol cannot tell.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, Final

from weed_core.link.items import WireItem
from weed_core.link.port import Port, Vehicle
from weed_core.link.protocol import (
    ACCEPTED,
    CANCELLED,
    NAMES,
    REQUESTS,
    Progress,
    Timing,
    TransferError,
    ack_message,
    item_message,
    refused,
)

ASIDE: Final = REQUESTS | {"MISSION_ACK"}  # what the vehicle says about a finished list


class Order:
    """Place a vehicle's messages in its sending order by their MAVLink sequence numbers.

    Fed every message of one sender (system and component) as it arrives. The byte is unwrapped
    against the newest seen: up to 127 behind is an older message the link held back, up to 128
    ahead a newer one (what was lost in between does not matter).
    """

    def __init__(self) -> None:
        self.newest: int | None = None  # unwrapped
        self.raw = 0  # the newest's byte

    def stamp(self, msg: Any) -> int:
        """Return ``msg``'s place in the sender's order (larger: sent later)."""
        seq = int(msg.get_seq())
        if self.newest is None:
            self.newest, self.raw = seq, seq
            return seq
        delta = (seq - self.raw) % 256
        if delta >= 128:
            delta -= 256
        value = self.newest + delta
        if delta > 0:
            self.newest, self.raw = value, seq
        return value


@dataclass
class _Asked:
    stamp: int  # the newest request since the vehicle reopened the list
    highest: int  # the highest item it asked for since


class Finished:
    """The lists an upload has finished, and the ones the vehicle has reopened."""

    def __init__(self, port: Port, vehicle: Vehicle, timing: Timing, progress: Progress) -> None:
        self.port, self.vehicle, self.timing, self.progress = port, vehicle, timing, progress
        self.order = Order()
        self.lists: dict[int, tuple[WireItem, ...]] = {}
        self.acked: dict[int, int] = {}  # list -> the vehicle's latest ACCEPTED ack, stamped
        self.reopened: dict[int, _Asked] = {}
        self.budget = 0  # requests for finished lists a sane vehicle could make

    def add(
        self, code: int, items: tuple[WireItem, ...], ack: int, asked: list[tuple[int, int]]
    ) -> None:
        """Count list ``code`` finished by the ack stamped ``ack``; ``asked``: (stamp, seq)."""
        self.lists[code], self.acked[code] = items, ack
        self.budget += (len(items) + 1) * (self.timing.retries + 2)
        later = [(stamp, seq) for stamp, seq in asked if stamp > ack]
        if later:  # the vehicle started over before its first ack reached us
            self.reopened[code] = _Asked(max(s for s, _ in later), max(q for _, q in later))

    def take(self, msg: Any, stamp: int) -> bool:
        """Answer a request for a finished list, or close it on its ack; True when progress."""
        code = int(getattr(msg, "mission_type", 0))
        items = self.lists.get(code)
        if items is None or stamp < self.acked[code]:
            return False  # not ours, or sent before the vehicle acked the list: stale
        asked = self.reopened.get(code)
        kind = NAMES[code]
        if msg.get_type() == "MISSION_ACK":
            if asked is None or stamp < asked.stamp:
                if asked is None and msg.type == ACCEPTED:
                    self.acked[code] = stamp  # a repeat of the ack we had
                return False
            if msg.type != ACCEPTED:
                raise self._lost(code, f"{refused(msg.type, kind, len(items))} after it")
            if asked.highest < len(items) - 1:
                n = len(items)
                raise self._lost(code, f"acknowledged it after {asked.highest + 1} of {n} items")
            del self.reopened[code]
            self.acked[code] = stamp
            return True
        seq = int(msg.seq)
        if not 0 <= seq < len(items):
            raise self._lost(code, f"then asked for {kind} item {seq} of {len(items)}")
        self.budget -= 1
        if self.budget < 0:
            raise self._lost(code, f"then kept asking for the same {kind} items")
        if asked is None:
            self.reopened[code] = _Asked(stamp, seq)
        else:
            asked.stamp, asked.highest = max(asked.stamp, stamp), max(asked.highest, seq)
        legacy = msg.get_type() == "MISSION_REQUEST"
        self.port.send(item_message(items[seq], self.vehicle, legacy))
        self.progress.served_again += 1
        return True

    def _lost(self, code: int, what: str) -> TransferError:
        """Cancel the vehicle's reopened transfer of ``code``; return the error saying why."""
        self.port.send(ack_message(self.vehicle, CANCELLED, code))
        return TransferError(
            f"the vehicle started its {NAMES[code]} list over (a late copy of our "
            f"MISSION_COUNT) and {what}; it may hold only part of that list: upload again"
        )

    def settle(self) -> None:
        """Listen after the last list, answering reopened lists until the vehicle acks them.

        Quiet for ``settle_s`` with nothing reopened ends it; a reopened list is a transfer
        under way and gets a transfer's patience, ``retries + 1`` timeouts without a word.
        """
        t = self.timing
        patience = max(t.settle_s, (t.retries + 1) * t.timeout_s)
        v, last = self.vehicle, time.monotonic()
        while (left := last + (patience if self.reopened else t.settle_s) - time.monotonic()) > 0:
            msg = self.port.recv(left)
            if msg is None or (msg.get_srcSystem(), msg.get_srcComponent()) != (
                v.system,
                v.component,
            ):
                continue
            stamp = self.order.stamp(msg)  # every message of the vehicle, to keep the order
            if msg.get_type() not in ASIDE:
                continue
            if getattr(msg, "target_system", 0) in (0, self.port.system) and self.take(msg, stamp):
                last = time.monotonic()
        if self.reopened:
            quiet = f"did not finish it ({patience:g} s without a word)"
            raise self._lost(min(self.reopened), quiet)
