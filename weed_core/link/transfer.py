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
acks early raises :class:`TransferError`, never a success for a partial mission. A hostile or
broken peer cannot hold us: every wait has a deadline that only progress extends, a download
refuses a MISSION_COUNT above ``Timing.max_items`` before storing anything, and repeated
requests are capped.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Final

from weed_core.link.items import MISSION_TYPES, MissionType, WireItem, WirePlan, f32
from weed_core.link.port import LinkError, Port, Vehicle

_ACCEPTED: Final = 0  # MAV_MISSION_ACCEPTED
_NO_SPACE: Final = 4
_CANCELLED: Final = 14  # MAV_MISSION_OPERATION_CANCELLED
_RESULTS: Final = {
    1: "ERROR",
    2: "UNSUPPORTED_FRAME",
    3: "UNSUPPORTED",
    4: "NO_SPACE",
    5: "INVALID",
    6: "INVALID_PARAM1",
    7: "INVALID_PARAM2",
    8: "INVALID_PARAM3",
    9: "INVALID_PARAM4",
    10: "INVALID_PARAM5_X",
    11: "INVALID_PARAM6_Y",
    12: "INVALID_PARAM7",
    13: "INVALID_SEQUENCE",
    14: "OPERATION_CANCELLED",
    15: "DENIED",
}


class TransferError(LinkError):
    """A mission transfer that did not complete; nothing partial is reported as done."""


@dataclass(frozen=True)
class Timing:
    """How long to wait and how often to retry (the mission protocol's defaults)."""

    timeout_s: float = 1.5  # [s] for each answer
    retries: int = 5  # resends of one message before giving up
    max_items: int = 5000  # a download refuses a longer list (a hostile MISSION_COUNT)


@dataclass
class Progress:
    """What a transfer did, for the report and the log."""

    sent: dict[str, int] = field(default_factory=dict)  # items per mission type
    resends: int = 0


def _mav() -> Any:
    from pymavlink import mavutil

    return mavutil.mavlink


class _Exchange:
    """One conversation with the vehicle: a deadline that progress extends, resends counted."""

    def __init__(self, port: Port, vehicle: Vehicle, timing: Timing, progress: Progress) -> None:
        self.port, self.vehicle, self.timing, self.progress = port, vehicle, timing, progress
        self.last: Any = None
        self.tries = 0
        self.deadline = 0.0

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
                    raise TransferError(
                        f"the vehicle stopped answering ({what}; nothing for {waited:g} s, "
                        f"{self.timing.retries + 1} timeouts of {self.timing.timeout_s:g} s)"
                    )
                if self.last is not None:
                    self.progress.resends += 1
                    self.port.send(self.last)
                self.deadline = time.monotonic() + self.timing.timeout_s
                continue
            if msg.get_type() not in types or msg.get_srcSystem() != self.vehicle.system:
                continue
            if msg.get_srcComponent() != self.vehicle.component:
                continue
            if getattr(msg, "mission_type", 0) != kind:
                continue
            if getattr(msg, "target_system", 0) not in (0, self.port.system):
                continue  # addressed to another ground station
            return msg

    def cancel(self, kind: int) -> None:
        v = self.vehicle
        self.port.send(_mav().MAVLink_mission_ack_message(v.system, v.component, _CANCELLED, kind))


def _item_message(item: WireItem, vehicle: Vehicle, legacy: bool) -> Any:
    mav = _mav()
    p = item.params
    args = (vehicle.system, vehicle.component, item.seq, item.frame, item.command, 0, 1, *p)
    if legacy:  # MISSION_REQUEST asks for the float MISSION_ITEM
        x, y = item.x / 1e7, item.y / 1e7
        return mav.MAVLink_mission_item_message(*args, x, y, item.z, item.mission_type)
    return mav.MAVLink_mission_item_int_message(*args, item.x, item.y, item.z, item.mission_type)


def _refused(result: int, kind_name: str, count: int) -> TransferError:
    name = _RESULTS.get(result, str(result))
    if result == _NO_SPACE:
        return TransferError(
            f"the vehicle has no room for {count} {kind_name} item(s) (MAV_MISSION_NO_SPACE); "
            "nothing was cut: shorten the route or split the mission"
        )
    return TransferError(f"the vehicle refused the {kind_name} list: MAV_MISSION_{name}")


def upload_list(
    port: Port,
    vehicle: Vehicle,
    kind: MissionType,
    items: tuple[WireItem, ...],
    timing: Timing,
    progress: Progress,
) -> None:
    """Upload one list; return once the vehicle accepted all of it, else raise TransferError."""
    code = MISSION_TYPES[kind]
    ex = _Exchange(port, vehicle, timing, progress)
    count = len(items)
    ex.send(_mav().MAVLink_mission_count_message(vehicle.system, vehicle.component, count, code))
    highest = -1
    budget = (count + 1) * (timing.retries + 2)  # requests a sane vehicle could make
    want = {"MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"}
    while True:
        msg = ex.next(want, code, f"{kind} upload, item {highest + 1} of {count}")
        if msg.get_type() == "MISSION_ACK":
            if msg.type != _ACCEPTED:
                raise _refused(msg.type, kind, count)
            if highest == count - 1:
                progress.sent[kind] = count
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
        ex.send(
            _item_message(items[seq], vehicle, msg.get_type() == "MISSION_REQUEST"), resend=False
        )
        highest = max(highest, seq)


def wire_of(msg: Any, seq: int, code: int) -> WireItem:
    """Read a MISSION_ITEM_INT (or the float MISSION_ITEM) as a wire item of list ``code``."""
    params = (f32(msg.param1), f32(msg.param2), f32(msg.param3), f32(msg.param4))
    if msg.get_type() == "MISSION_ITEM":
        x, y = round(float(msg.x) * 1e7), round(float(msg.y) * 1e7)
    else:
        x, y = int(msg.x), int(msg.y)
    z = f32(msg.z) if math.isfinite(msg.z) else 0.0
    return WireItem(seq, int(msg.frame), int(msg.command), params, x, y, z, code)


def download_list(
    port: Port, vehicle: Vehicle, kind: MissionType, timing: Timing, progress: Progress
) -> tuple[WireItem, ...]:
    """Download one list the vehicle holds; raise TransferError if it cannot complete."""
    mav = _mav()
    code = MISSION_TYPES[kind]
    sysid, compid = vehicle.system, vehicle.component
    ex = _Exchange(port, vehicle, timing, progress)
    ex.send(mav.MAVLink_mission_request_list_message(sysid, compid, code))
    msg = ex.next({"MISSION_COUNT", "MISSION_ACK"}, code, f"{kind} list size")
    if msg.get_type() == "MISSION_ACK":
        raise _refused(msg.type, kind, 0)
    count = int(msg.count)
    if count > timing.max_items:
        port.send(mav.MAVLink_mission_ack_message(sysid, compid, _NO_SPACE, code))
        raise TransferError(
            f"the vehicle says its {kind} list has {count} items, more than the "
            f"{timing.max_items} a download takes; refused"
        )
    out: list[WireItem] = []
    for seq in range(count):
        ex.send(mav.MAVLink_mission_request_int_message(sysid, compid, seq, code))
        while True:
            item = ex.next(
                {"MISSION_ITEM_INT", "MISSION_ITEM", "MISSION_ACK"},
                code,
                f"{kind} download, item {seq} of {count}",
            )
            if item.get_type() == "MISSION_ACK":
                raise _refused(item.type, kind, count)
            if int(item.seq) == seq:  # duplicates and late answers to a resent request
                break
        out.append(wire_of(item, seq, code))
    port.send(mav.MAVLink_mission_ack_message(sysid, compid, _ACCEPTED, code))
    progress.sent[kind] = count
    return tuple(out)


def upload(
    port: Port,
    vehicle: Vehicle,
    plan: WirePlan,
    timing: Timing | None = None,
    capacity: int | None = None,
) -> Progress:
    """Upload route, fence and rally lists in turn; raise TransferError at the first failure.

    ``capacity``: the most mission items the vehicle holds, when known (ArduPilot on a Pixhawk:
    about 700); a longer route is refused before anything is sent, never cut.
    """
    timing = timing or Timing()
    if capacity is not None and len(plan.mission) > capacity:
        raise TransferError(
            f"the route needs {len(plan.mission)} mission items and the vehicle holds "
            f"{capacity}; nothing was sent (shorten the route or split the mission)"
        )
    progress = Progress()
    for kind in MISSION_TYPES:
        upload_list(port, vehicle, kind, plan.of(kind), timing, progress)
    return progress


def download(port: Port, vehicle: Vehicle, timing: Timing | None = None) -> WirePlan:
    """Download the route, fence and rally lists the vehicle holds."""
    timing = timing or Timing()
    progress = Progress()
    lists = [download_list(port, vehicle, kind, timing, progress) for kind in MISSION_TYPES]
    return WirePlan(*lists)
