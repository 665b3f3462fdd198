"""A scan as the mission items an ArduPilot rover executes: turns in place at the waypoint.

ArduPilot Rover's AUTO mode runs MAV_CMD_NAV_SET_YAW_SPEED (213: param 1 angle in degrees,
param 2 speed in m/s, param 3 1 = relative to the current heading, 0 = compass) as a navigation
command that ends once the heading is reached; with speed 0 the rover turns on the spot, which
our omnidirectional robot does. It does not run MAV_CMD_CONDITION_YAW (115): Rover's
``start_command`` has no case for it and ``verify_command`` skips it with "Skipping invalid cmd",
and a condition command would run while driving to the next point, not at this one. A scan is
therefore written after its waypoint as

- for a sector (a compass centre): one absolute turn to the sector's start,
  ``centre - sweep / 2``;
- then ``ceil(sweep / 90)`` equal relative turns covering the sweep (a relative angle is wrapped
  to +-180 degrees by the autopilot, so one turn must stay well below half a circle).

Reading takes back a run of speed-0 NAV_SET_YAW_SPEED items after a waypoint as that waypoint's
scan. The turn rate and frame step have no MAVLink field (the rover turns at its own
``ATC_STR_RAT_MAX``); the export says so, and reading gives the scan the model's defaults. PX4
has no NAV_SET_YAW_SPEED; it reports such an item as unsupported.
"""

from __future__ import annotations

import math
from typing import Any, Final

from weed_core.mission.model import Scan

NAV_SET_YAW_SPEED: Final = 213
FRAME_MISSION: Final = 2
MAX_TURN_DEG: Final = 90.0  # [deg] one relative turn; the autopilot wraps angles to +-180


def scan_turns(scan: Scan) -> list[tuple[float, ...]]:
    """Return the params (seven, None for NaN) of the turns that perform ``scan``."""
    out: list[tuple[float, ...]] = []
    if scan.center_deg is not None:
        start = (scan.center_deg - scan.sweep_deg / 2.0) % 360.0
        out.append((start, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0))
    n = max(1, math.ceil(scan.sweep_deg / MAX_TURN_DEG - 1e-9))
    step = scan.sweep_deg / n
    out.extend((step, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0) for _ in range(n))
    return out


def is_scan_turn(command: int, params: tuple[float | None, ...]) -> bool:
    """Tell whether an item is one of a scan's turns (a NAV_SET_YAW_SPEED at speed 0)."""
    return command == NAV_SET_YAW_SPEED and (params[1] or 0.0) == 0.0


def scan_of_turns(turns: list[tuple[float | None, ...]]) -> dict[str, Any] | None:
    """Rebuild a scan (plain data) from its turns; None when they sweep nothing.

    An absolute turn names where the sweep starts; relative ones add up to the sweep, which is
    capped at a full turn. A later absolute turn starts a new reading of the sector.
    """
    start: float | None = None
    sweep = 0.0
    for p in turns:
        angle = p[0] or 0.0
        if (p[2] or 0.0) >= 0.5:
            sweep += abs(angle)
        else:
            start, sweep = angle % 360.0, 0.0
    if sweep <= 0.0:
        return None
    sweep = min(sweep, 360.0)
    scan: dict[str, Any] = {"sweep_deg": round(sweep, 6)}
    if start is not None and sweep < 360.0:
        scan["center_deg"] = round((start + sweep / 2.0) % 360.0, 6) % 360.0
    return scan
