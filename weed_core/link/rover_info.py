"""What our simulated rover says about itself when a ground station asks: version and parameters.

QGroundControl, on connecting, asks for AUTOPILOT_VERSION (MAV_CMD_REQUEST_MESSAGE 148, or the
older MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES) to learn what the vehicle supports, and for the
parameter list (PARAM_REQUEST_LIST), which it waits for before it calls the vehicle ready.
The rover answers both: capabilities MISSION_INT, MAVLINK2, MISSION_FENCE and MISSION_RALLY,
and a short parameter list of values the simulator really uses (its system id, its speeds).
Writes to parameters (PARAM_SET) are answered with the unchanged value: the simulator's
settings come from the mission file.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Final

from weed_core.robot.config import RobotConfig

AUTOPILOT_VERSION_ID: Final = 148
REQUEST_MESSAGE: Final = 512
REQUEST_CAPABILITIES: Final = 520


def _mav() -> Any:
    from pymavlink import mavutil

    return mavutil.mavlink


def parameters(config: RobotConfig | None = None) -> dict[str, float]:
    """Return the rover's parameters (ArduPilot Rover's names for what our simulator has)."""
    cfg = config or RobotConfig()
    return {
        "SYSID_THISMAV": 1.0,
        "WP_SPEED": cfg.conservative_speed_mps,  # [m/s] the default route speed
        "CRUISE_SPEED": cfg.conservative_speed_mps,
        "SPEED_MAX": cfg.maximum_speed_mps,  # [m/s]
    }


class RoverInfo:
    """Answer AUTOPILOT_VERSION requests and the parameter protocol through ``send``."""

    def __init__(self, send: Callable[[Any], None], config: RobotConfig | None = None) -> None:
        self.send = send
        self.params = parameters(config)
        self.pending = False

    def version(self) -> None:
        """Send AUTOPILOT_VERSION with what the rover supports."""
        mav = _mav()
        caps = (
            mav.MAV_PROTOCOL_CAPABILITY_MISSION_INT
            | mav.MAV_PROTOCOL_CAPABILITY_MAVLINK2
            | mav.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
            | mav.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY
        )
        zero8 = [0] * 8
        self.send(
            mav.MAVLink_autopilot_version_message(caps, 0, 0, 0, 0, zero8, zero8, zero8, 0, 0, 0)
        )

    def request(self, command: int, msg: Any) -> int | None:
        """Answer a COMMAND_LONG asking for the version; its MAV_RESULT, or None if not ours."""
        mav = _mav()
        asked = command == REQUEST_MESSAGE and round(msg.param1) == AUTOPILOT_VERSION_ID
        if asked or command == REQUEST_CAPABILITIES:
            self.pending = True  # sent by flush(), after the ack, as the protocol orders them
            return int(mav.MAV_RESULT_ACCEPTED)
        return None

    def flush(self) -> None:
        """Send the message a request asked for, once its COMMAND_ACK has gone."""
        if self.pending:
            self.pending = False
            self.version()

    def _value(self, name: str) -> None:
        mav = _mav()
        names = list(self.params)
        self.send(
            mav.MAVLink_param_value_message(
                name.encode(),
                self.params[name],
                mav.MAV_PARAM_TYPE_REAL32,
                len(names),
                names.index(name),
            )
        )

    def handle(self, msg: Any) -> None:
        """Answer PARAM_REQUEST_LIST, PARAM_REQUEST_READ and PARAM_SET (unchanged values)."""
        kind = msg.get_type()
        if kind == "PARAM_REQUEST_LIST":
            for name in self.params:
                self._value(name)
        elif kind in ("PARAM_REQUEST_READ", "PARAM_SET"):
            names = list(self.params)
            name = str(msg.param_id).rstrip("\x00")
            if kind == "PARAM_REQUEST_READ" and name not in self.params and msg.param_index >= 0:
                name = names[msg.param_index] if msg.param_index < len(names) else ""
            if name in self.params:
                self._value(name)
