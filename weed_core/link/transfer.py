"""The MAVLink mission protocol, ground station side: upload and download the three lists.

Upload: MISSION_COUNT, then the vehicle asks for each item (MISSION_REQUEST_INT, or the older
MISSION_REQUEST) and we answer with MISSION_ITEM_INT, until it sends MISSION_ACK. Download:
MISSION_REQUEST_LIST, the vehicle's MISSION_COUNT, then we ask for each item and end with our
MISSION_ACK. As the protocol specifies, the side that asks resends its question after a timeout
(1.5 s by default: our MISSION_COUNT and MISSION_REQUEST_LIST, our MISSION_REQUEST_INTs in a
download; in an upload the vehicle re-asks for an item it did not get) and gives up after a
number of retries (5), cancelling the transfer with a MISSION_ACK so the vehicle does not wait.

An upload is reported as done only on an ACCEPTED ack after the vehicle has asked for the last
item: a vehicle that stops answering, refuses (NO_SPACE and the other MAV_MISSION_RESULTs) or
acks early raises :class:`TransferError`, never a success for a partial mission. The one
exception to "an ACCEPTED ack": a vehicle that asked for the last item and then said nothing.
It sends its ack once and the protocol has no message to ask for it again, so the loss of that
one packet would fail an upload the vehicle most likely holds whole; the upload reads the list
back instead (:mod:`weed_core.link.verify`) and counts it accepted only if every item is equal
(``Progress.verified``), else fails saying what the read-back found. Acks and
requests are matched on ``mission_type``, so one list's late messages never count for another,
and a list the vehicle starts over after its ack (a late copy of our count) is answered again
until it is whole (:mod:`weed_core.link.reopen`). A hostile or broken peer cannot hold us:
every wait has a deadline that only progress extends, a download refuses a MISSION_COUNT above
``Timing.max_items`` before storing anything, and repeated requests are capped.
"""

from __future__ import annotations

import time
from typing import Any

from weed_core.link.items import MISSION_TYPES, MissionType, WireItem, WirePlan
from weed_core.link.port import Port, Vehicle
from weed_core.link.protocol import (
    ACCEPTED,
    CANCELLED,
    NO_SPACE,
    Progress,
    Timing,
    TransferError,
    ack_message,
    item_message,
    mav,
    refused,
    wire_of,
)
from weed_core.link.reopen import ASIDE, Finished, Order
from weed_core.link.verify import difference

__all__ = ["Progress", "Timing", "TransferError", "download", "upload", "wire_of"]


class _SilentError(TransferError):
    """The vehicle said nothing for the whole wait (after our resends): it stopped answering."""


class _Exchange:
    """One conversation with the vehicle: a deadline that progress extends, resends counted.

    ``finished``: in an upload, the lists it has finished; the vehicle's requests and acks for
    them go there (a list the vehicle reopened). Every message of the vehicle is stamped with
    its place in the vehicle's sending order (:attr:`stamp`: of the one :meth:`next` returned).
    """

    def __init__(
        self,
        port: Port,
        vehicle: Vehicle,
        timing: Timing,
        progress: Progress,
        finished: Finished | None = None,
    ) -> None:
        self.port, self.vehicle, self.timing, self.progress = port, vehicle, timing, progress
        self.finished = finished
        self.order = finished.order if finished else Order()
        self.last: Any = None
        self.tries = 0
        self.deadline = 0.0
        self.stamp = 0

    def send(self, msg: Any, *, resend: bool = True) -> None:
        """Send ``msg``; on a timeout it is sent again when ``resend``, else only waited on.

        The side that asks resends its question: a count or a request. An item is an answer:
        the vehicle asks again for one it did not get, and an item sent unasked would reach a
        vehicle that is already waiting for the next one (MAVSDK then gives up the transfer).
        """
        self.port.send(msg)
        self.last = msg if resend else None
        self.tries = 0
        self.deadline = time.monotonic() + self.timing.timeout_s

    def next(self, types: set[str], kind: int, what: str) -> Any:
        """Return the vehicle's next message of ``types`` for list ``kind``; resend on timeouts."""
        while True:
            left = self.deadline - time.monotonic()
            msg = self.port.recv(left) if left > 0 else None
            if msg is None:
                if time.monotonic() < self.deadline:
                    continue
                self.tries += 1
                if self.tries > self.timing.retries:
                    self.cancel(kind)
                    waited = (self.timing.retries + 1) * self.timing.timeout_s
                    raise _SilentError(
                        f"the vehicle stopped answering ({what}; nothing for {waited:g} s, "
                        f"{self.timing.retries + 1} timeouts of {self.timing.timeout_s:g} s)"
                    )
                if self.last is not None:
                    self.progress.resends += 1
                    self.port.send(self.last)
                self.deadline = time.monotonic() + self.timing.timeout_s
                continue
            if msg.get_srcSystem() != self.vehicle.system:
                continue
            if msg.get_srcComponent() != self.vehicle.component:
                continue
            stamp = self.order.stamp(msg)
            if getattr(msg, "target_system", 0) not in (0, self.port.system):
                continue  # addressed to another ground station
            name, of = msg.get_type(), getattr(msg, "mission_type", 0)
            if of != kind:
                if self.finished and name in ASIDE and self.finished.take(msg, stamp):
                    # the vehicle is busy with a reopened list: wait on, resend later
                    self.tries = 0
                    self.deadline = time.monotonic() + self.timing.timeout_s
                continue
            if name in types:
                self.stamp = stamp
                return msg

    def cancel(self, kind: int) -> None:
        v = self.vehicle
        self.port.send(mav().MAVLink_mission_ack_message(v.system, v.component, CANCELLED, kind))


def upload_list(
    port: Port,
    vehicle: Vehicle,
    kind: MissionType,
    items: tuple[WireItem, ...],
    timing: Timing,
    progress: Progress,
    finished: Finished | None = None,
) -> None:
    """Upload one list; return once the vehicle accepted all of it, else raise TransferError.

    ``finished``: the lists this upload already sent, answered again if the vehicle reopens
    one; this list joins them once accepted.
    """
    code = MISSION_TYPES[kind]
    ex = _Exchange(port, vehicle, timing, progress, finished)
    count = len(items)
    ex.send(mav().MAVLink_mission_count_message(vehicle.system, vehicle.component, count, code))
    highest = -1
    budget = (count + 1) * (timing.retries + 2)  # requests a sane vehicle could make
    asked: list[tuple[int, int]] = []  # (stamp, seq) of each request, for a list reopened early
    want = {"MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"}
    while True:
        try:
            msg = ex.next(want, code, f"{kind} upload, item {highest + 1} of {count}")
        except _SilentError:
            if highest < count - 1:
                raise
            # it asked for every item, then said nothing: its one ack was likely lost
            stamp = _read_back(port, vehicle, kind, items, timing, progress, finished)
            progress.sent[kind] = count
            progress.verified.append(kind)
            if finished is not None:
                finished.add(code, items, stamp, asked)
            return
        if msg.get_type() == "MISSION_ACK":
            if msg.type != ACCEPTED:
                raise refused(msg.type, kind, count)
            if highest == count - 1:
                progress.sent[kind] = count
                if finished is not None:
                    finished.add(code, items, ex.stamp, asked)
                return
            raise TransferError(
                f"the vehicle acknowledged the {kind} list after only {highest + 1} of "
                f"{count} items; treated as failed (a partial mission is not a success)"
            )
        seq = int(msg.seq)
        if not 0 <= seq < count:
            ex.cancel(code)
            raise TransferError(f"the vehicle asked for {kind} item {seq} of {count}")
        budget -= 1
        if budget < 0:
            ex.cancel(code)
            raise TransferError(f"the vehicle keeps asking for the same {kind} items; cancelled")
        asked.append((ex.stamp, seq))
        ex.send(
            item_message(items[seq], vehicle, msg.get_type() == "MISSION_REQUEST"), resend=False
        )
        highest = max(highest, seq)


def _read_back(
    port: Port,
    vehicle: Vehicle,
    kind: MissionType,
    items: tuple[WireItem, ...],
    timing: Timing,
    progress: Progress,
    finished: Finished | None,
) -> int:
    """Download list ``kind`` and check it is ``items``; return the stamp of its count.

    Raise TransferError saying the final ack was lost and what the read-back found. The count's
    stamp stands in for the lost ack: a request the vehicle sends after it reopens the list.
    """
    waited = (timing.retries + 1) * timing.timeout_s
    lost = (
        f"the vehicle asked for all {len(items)} {kind} item(s), then its final MISSION_ACK "
        f"never came (nothing for {waited:g} s); the {kind} list was read back"
    )
    readback = Progress()
    try:
        held, stamp = _download_list(port, vehicle, kind, timing, readback, finished)
    except TransferError as exc:
        raise TransferError(f"{lost}, the read-back failed: {exc}") from None
    finally:
        progress.resends += readback.resends
    ardupilot = vehicle.autopilot == mav().MAV_AUTOPILOT_ARDUPILOTMEGA
    found = difference(items, held, home_item=ardupilot and kind == "mission")
    if found is not None:
        raise TransferError(f"{lost}: {found}; treated as failed (upload again)")
    return stamp


def download_list(
    port: Port, vehicle: Vehicle, kind: MissionType, timing: Timing, progress: Progress
) -> tuple[WireItem, ...]:
    """Download one list the vehicle holds; raise TransferError if it cannot complete."""
    return _download_list(port, vehicle, kind, timing, progress, None)[0]


def _download_list(
    port: Port,
    vehicle: Vehicle,
    kind: MissionType,
    timing: Timing,
    progress: Progress,
    finished: Finished | None,
) -> tuple[tuple[WireItem, ...], int]:
    """Download one list; return it with the stamp of the vehicle's MISSION_COUNT.

    ``finished``: in an upload's read-back, the lists the upload finished (answered again if
    the vehicle reopens one, and the vehicle's order kept across the read-back).
    """
    m = mav()
    code = MISSION_TYPES[kind]
    sysid, compid = vehicle.system, vehicle.component
    ex = _Exchange(port, vehicle, timing, progress, finished)
    ex.send(m.MAVLink_mission_request_list_message(sysid, compid, code))
    while True:
        msg = ex.next({"MISSION_COUNT", "MISSION_ACK"}, code, f"{kind} list size")
        if msg.get_type() == "MISSION_COUNT":
            break
        if msg.type != ACCEPTED:
            raise refused(msg.type, kind, 0)
        # ACCEPTED: a late ack of an upload of this list, not an answer to our request
    start = ex.stamp
    count = int(msg.count)
    if count > timing.max_items:
        port.send(ack_message(vehicle, NO_SPACE, code))
        raise TransferError(
            f"the vehicle says its {kind} list has {count} items, more than the "
            f"{timing.max_items} a download takes; refused"
        )
    out: list[WireItem] = []
    newest, newest_seq = -(1 << 40), -1  # the item the vehicle sent last, by its order
    for seq in range(count):
        if newest_seq + 1 < seq:
            _walk(port, vehicle, newest_seq + 1, code)  # it went back behind us: see below
        ex.send(m.MAVLink_mission_request_int_message(sysid, compid, seq, code))
        while True:
            item = ex.next(
                {"MISSION_ITEM_INT", "MISSION_ITEM", "MISSION_ACK"},
                code,
                f"{kind} download, item {seq} of {count}",
            )
            if item.get_type() == "MISSION_ACK":
                if item.type == ACCEPTED:
                    continue  # a late ack of an upload of this list: not for us
                raise refused(item.type, kind, count)
            got = int(item.seq)
            if ex.stamp > newest:  # sent after every item we have seen (not one held back)
                newest, newest_seq = ex.stamp, got
                if got + 1 < seq:
                    _walk(port, vehicle, got + 1, code)
            if got == seq:
                break
        out.append(wire_of(item, seq, code))
    port.send(ack_message(vehicle, ACCEPTED, code))
    progress.sent[kind] = count
    return tuple(out), start


def _walk(port: Port, vehicle: Vehicle, seq: int, code: int) -> None:
    """Ask again for item ``seq``, the one after the item the vehicle went back to.

    A late copy of an earlier request of ours sends the vehicle back to that item: it sends it
    again, after the newer ones. One that serves in order, as MAVSDK's does, then answers only
    a request for the item after it and ignores ours; asking for that (and so on, as each old
    item comes) walks it back to us, and the timeout's resend of our request finds it there.
    """
    v = vehicle
    port.send(mav().MAVLink_mission_request_int_message(v.system, v.component, seq, code))


def upload(
    port: Port,
    vehicle: Vehicle,
    plan: WirePlan,
    timing: Timing | None = None,
    capacity: int | None = None,
) -> Progress:
    """Upload route, fence and rally lists in turn; raise TransferError at the first failure.

    ``capacity``: the most mission items the vehicle holds, when known (ArduPilot on a Pixhawk:
    about 700); a longer route is refused before anything is sent, never cut. After the last
    list the upload listens ``timing.settle_s`` for a list the vehicle starts over.
    """
    timing = timing or Timing()
    if capacity is not None and len(plan.mission) > capacity:
        raise TransferError(
            f"the route needs {len(plan.mission)} mission items and the vehicle holds "
            f"{capacity}; nothing was sent (shorten the route or split the mission)"
        )
    progress = Progress()
    finished = Finished(port, vehicle, timing, progress)
    for kind in MISSION_TYPES:
        upload_list(port, vehicle, kind, plan.of(kind), timing, progress, finished)
    finished.settle()
    return progress


def download(port: Port, vehicle: Vehicle, timing: Timing | None = None) -> WirePlan:
    """Download the route, fence and rally lists the vehicle holds."""
    timing = timing or Timing()
    progress = Progress()
    lists = [download_list(port, vehicle, kind, timing, progress) for kind in MISSION_TYPES]
    return WirePlan(*lists)
