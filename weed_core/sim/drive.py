"""The drive the simulator steps: the robot core's controller, plant and driver heating.

:func:`make_robot` returns ``weed_core.robot.drive.Robot``. The runner only touches the
attributes listed in :class:`DriveLike`, so the closed loop stays decoupled from the core's
internals.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

from weed_core.robot.config import RobotConfig
from weed_core.robot.drive import DriveOutput, Robot
from weed_core.robot.kinematics import BodyTwist
from weed_core.robot.plant import RobotPlant
from weed_core.robot.thermal import DriverThermal


class DriveLike(Protocol):
    """What the runner reads and calls on the robot."""

    plant: RobotPlant
    thermal: DriverThermal

    @property
    def last_output(self) -> DriveOutput | None:
        """What the controller commanded in the last step (None before the first)."""

    def step(
        self,
        vx_mps: float,
        vy_mps: float,
        w_radps: float,
        dt_s: float,
        speed_limit_factor: float = 1.0,
        measured_angles_rad: Sequence[float] | None = None,
        thermal: bool = True,
    ) -> BodyTwist:
        """Run one control step with a body twist command."""


def make_robot(config: RobotConfig, x_m: float, y_m: float, yaw_rad: float) -> Robot:
    """Build the robot at a pose with its modules straight (a :class:`DriveLike`)."""
    return Robot(config, x_m, y_m, yaw_rad)
