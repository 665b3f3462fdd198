"""The mission protocol's vocabulary, shared by both directions of a transfer.

Results, timing, the error a transfer raises, and the messages built from or read into wire
items. :mod:`weed_core.link.transfer` runs the exchanges; :mod:`weed_core.link.reopen` answers
a vehicle that starts a finished list over.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Final

from weed_core.link.items import MISSION_TYPES, MissionType, WireItem, f32
from weed_core.link.port import LinkError, Vehicle

ACCEPTED: Final = 0  # MAV_MISSION_ACCEPTED
NO_SPACE: Final = 4
CANCELLED: Final = 14  # MAV_MISSION_OPERATION_CANCELLED
RESULTS: Final = {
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
REQUESTS: Final = frozenset({"MISSION_REQUEST_INT", "MISSION_REQUEST"})
NAMES: Final[dict[int, MissionType]] = {code: kind for kind, code in MISSION_TYPES.items()}


class TransferError(LinkError):
    """A mission transfer that did not complete; nothing partial is reported as done."""


@dataclass(frozen=True)
class Timing:
    """How long to wait and how often to retry (the mission protocol's defaults)."""

    timeout_s: float = 1.5  # [s] for each answer
    retries: int = 5  # resends of one message before giving up
    max_items: int = 5000  # a download refuses a longer list (a hostile MISSION_COUNT)
    # [s] an upload listens after its last ack for a list the vehicle reopens: longer than a
    # vehicle waits before it asks again (MAVSDK's vehicle side: 0.5 s)
    settle_s: float = 1.5


@dataclass
class Progress:
    """What a transfer did, for the report and the log."""

    sent: dict[str, int] = field(default_factory=dict)  # items per mission type
    resends: int = 0
    served_again: int = 0  # items sent again to a vehicle that reopened a finished list
    # lists whose final ack was lost and that were read back equal to what was sent
    verified: list[str] = field(default_factory=list)


def mav() -> Any:
    """Return pymavlink's MAVLink module (imported when first needed)."""
    from pymavlink import mavutil

    return mavutil.mavlink


def ack_message(vehicle: Vehicle, result: int, code: int) -> Any:
    """Return our MISSION_ACK to ``vehicle`` for list ``code``."""
    return mav().MAVLink_mission_ack_message(vehicle.system, vehicle.component, result, code)


def item_message(item: WireItem, vehicle: Vehicle, legacy: bool) -> Any:
    """Return the MISSION_ITEM_INT of ``item`` (the float MISSION_ITEM when ``legacy``)."""
    m = mav()
    p = item.params
    args = (vehicle.system, vehicle.component, item.seq, item.frame, item.command, 0, 1, *p)
    if legacy:  # MISSION_REQUEST asks for the float MISSION_ITEM
        x, y = item.x / 1e7, item.y / 1e7
        return m.MAVLink_mission_item_message(*args, x, y, item.z, item.mission_type)
    return m.MAVLink_mission_item_int_message(*args, item.x, item.y, item.z, item.mission_type)


def refused(result: int, kind_name: str, count: int) -> TransferError:
    """Return the error for a vehicle's non-ACCEPTED MISSION_ACK, named as the protocol does."""
    name = RESULTS.get(result, str(result))
    if result == NO_SPACE:
        return TransferError(
            f"the vehicle has no room for {count} {kind_name} item(s) (MAV_MISSION_NO_SPACE); "
            "nothing was cut: shorten the route or split the mission"
        )
    return TransferError(f"the vehicle refused the {kind_name} list: MAV_MISSION_{name}")


def wire_of(msg: Any, seq: int, code: int) -> WireItem:
    """Read a MISSION_ITEM_INT (or the float MISSION_ITEM) as a wire item of list ``code``."""
    params = (f32(msg.param1), f32(msg.param2), f32(msg.param3), f32(msg.param4))
    if msg.get_type() == "MISSION_ITEM":
        x, y = round(float(msg.x) * 1e7), round(float(msg.y) * 1e7)
    else:
        x, y = int(msg.x), int(msg.y)
    z = f32(msg.z) if math.isfinite(msg.z) else 0.0
    return WireItem(seq, int(msg.frame), int(msg.command), params, x, y, z, code)
