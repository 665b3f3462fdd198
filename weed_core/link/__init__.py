"""The vehicle link: a MAVLink mission upload and download, the way a ground station does it.

``upload_mission`` sends a mission's primary route, fence and rally points to a vehicle;
``download_mission`` builds a new mission of what a vehicle holds, with the change list. See
:mod:`weed_core.link.items` for the mapping and :mod:`weed_core.link.transfer` for the protocol.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from weed_core.link.items import Convention, WirePlan, mission_to_wire, wire_to_mission
from weed_core.link.port import LinkError, MavPort, Port, Vehicle, check_endpoint, wait_vehicle
from weed_core.link.transfer import Timing, TransferError, download, upload
from weed_core.mission.formats._common import Change
from weed_core.mission.model import Mission

__all__ = [
    "Downloaded",
    "LinkError",
    "MavPort",
    "Port",
    "Timing",
    "TransferError",
    "Uploaded",
    "Vehicle",
    "check_endpoint",
    "download_from",
    "download_mission",
    "upload_mission",
    "upload_to",
    "wait_vehicle",
]


@dataclass(frozen=True)
class Uploaded:
    """An upload the vehicle accepted whole: what it got and what the mission lost on the way.

    ``verified``: the lists whose final MISSION_ACK was lost and that were read back from the
    vehicle equal to what was sent (the others the vehicle acked ACCEPTED).
    """

    plan: WirePlan
    dropped: list[Change]
    vehicle: Vehicle
    resends: int
    verified: tuple[str, ...] = ()

    def as_dict(self) -> dict[str, Any]:
        """Return the ``--json`` summary: item counts per list, what was dropped, the vehicle."""
        return {
            "items": len(self.plan.mission),
            "fence_items": len(self.plan.fence),
            "rally_items": len(self.plan.rally),
            "dropped": [str(c) for c in self.dropped],
            "vehicle": self.vehicle.as_dict(),
            "resends": self.resends,
            "verified": list(self.verified),
        }


@dataclass(frozen=True)
class Downloaded:
    """A new mission built of what the vehicle holds, with the change list."""

    mission: Mission
    plan: WirePlan
    notes: list[Change]
    vehicle: Vehicle


def _convention(vehicle: Vehicle, convention: Convention | None) -> Convention:
    if convention is not None:
        return convention
    return "ardupilot" if vehicle.convention == "ardupilot" else "px4"


def upload_to(
    port: Port,
    vehicle: Vehicle,
    mission: Mission,
    *,
    convention: Convention | None = None,
    timing: Timing | None = None,
    capacity: int | None = None,
) -> Uploaded:
    """Upload ``mission`` over an open port; raise TransferError unless all of it was accepted."""
    plan, lost = mission_to_wire(mission, _convention(vehicle, convention))
    progress = upload(port, vehicle, plan, timing, capacity)
    return Uploaded(plan, lost, vehicle, progress.resends, tuple(progress.verified))


def download_from(
    port: Port,
    vehicle: Vehicle,
    *,
    convention: Convention | None = None,
    timing: Timing | None = None,
) -> Downloaded:
    """Download what the vehicle holds over an open port as a new mission."""
    plan = download(port, vehicle, timing)
    notes: list[Change] = []
    mission = wire_to_mission(plan, _convention(vehicle, convention), notes)
    return Downloaded(mission, plan, notes, vehicle)


def upload_mission(endpoint: str, mission: Mission, **kwargs: Any) -> Uploaded:
    """Connect to ``endpoint``, wait for the vehicle and upload ``mission``."""
    port = MavPort(endpoint)
    try:
        port.heartbeat()
        return upload_to(port, wait_vehicle(port), mission, **kwargs)
    finally:
        port.close()


def download_mission(endpoint: str, **kwargs: Any) -> Downloaded:
    """Connect to ``endpoint``, wait for the vehicle and download its mission."""
    port = MavPort(endpoint)
    try:
        port.heartbeat()
        return download_from(port, wait_vehicle(port), **kwargs)
    finally:
        port.close()
