"""The robot: configuration, kinematics, module control, plant and motor-driver heating.

Drive API (what the simulator calls every control step; plain Python floats and tuples)
-------------------------------------------------------------------------------------------
Frames: body x forward (towards module 1), y left, yaw rates CCW; the world is local ENU (yaw CCW
from east). Wheel order v1..v6 is the paper's: left, right of module 1, then 2, then 3. Module
angles are relative to the body, within +-90 deg. The paper's Z-down (clockwise) angles are
negated at this boundary.

The whole robot, one call per step::

    robot = Robot(config, x_m=0.0, y_m=0.0, yaw_rad=0.0)
    twist = robot.step(vx_mps, vy_mps, w_radps, dt_s, speed_limit_factor=k)  # body frame
    robot.plant.x_m, robot.plant.y_m, robot.plant.yaw_rad      # truth pose, ENU
    robot.plant.module_angles_rad, robot.plant.wheel_speeds_mps  # potentiometers, encoders
    twist.slip_mps                                              # FK residual this step
    robot.last_output.target_angles_rad, robot.last_output.flipped
    robot.thermal.temps_c, robot.thermal.derate_factor, robot.thermal.shutdown
    robot.plant.set_brake(i, True)                              # lock module i (0-based)

``speed_limit_factor`` is the paper's k (sonar) and multiplies the wheel speed limit together with
the drivers' derating factor; a world-frame velocity is rotated into the body frame by the caller
with :func:`body_from_world` (best with the mid-step yaw, ``yaw + w dt / 2``, where the plant
integrates). Braked modules (``plant.set_brake``) are not steered. ``robot.step``
accepts ``measured_angles_rad`` (noisy potentiometers) and ``thermal=False`` (then call
``robot.thermal.load(wheel_speeds, dt)`` every step and ``robot.thermal.advance()`` at a lower
rate yourself).

The pieces, usable alone:

* :class:`DriveController` ``.step(vx, vy, w, measured_angles, dt, speed_limit_factor)`` ->
  :class:`DriveOutput` (six wheel commands, targets, steering rates, flips, desaturation k);
* :class:`RobotPlant` ``.step(wheel_commands, dt)`` -> :class:`BodyTwist`;
* :class:`DriverThermal` ``.step(wheel_speeds, dt)`` -> derating factor;
* pure kinematics: :func:`module_targets`, :func:`wheel_speeds`, :func:`desaturate`,
  :func:`forward_kinematics`, the ICR form :func:`twist_from_icr` and the paper's modes
  :func:`straight_mode` (eq. 5-7), :func:`constant_orientation_mode` (eq. 8-10),
  :func:`rotating_body_mode` (eq. 11-12); steering :func:`p_steer_rate` (eq. 2-4).
"""

from weed_core.robot.config import (
    CameraConfig,
    CompassConfig,
    GpsConfig,
    MotorConfig,
    OdometryConfig,
    RobotConfig,
    SonarConfig,
    SteeringConfig,
    ThermalConfig,
)
from weed_core.robot.drive import DriveController, DriveOutput, Robot
from weed_core.robot.icr import (
    ModeDrive,
    constant_orientation_mode,
    icr_of_twist,
    rotating_body_mode,
    straight_mode,
    twist_about_point,
    twist_from_icr,
)
from weed_core.robot.kinematics import (
    BodyTwist,
    DriveGeometry,
    ModuleTargets,
    body_from_world,
    choose_angle,
    desaturate,
    forward_kinematics,
    geometry_of,
    module_targets,
    pivot_velocities,
    wheel_speeds,
)
from weed_core.robot.plant import RobotPlant
from weed_core.robot.steering import SteeringController, p_steer_rate
from weed_core.robot.thermal import DriverThermal, wheel_currents_a

__all__ = [
    "BodyTwist",
    "CameraConfig",
    "CompassConfig",
    "DriveController",
    "DriveGeometry",
    "DriveOutput",
    "DriverThermal",
    "GpsConfig",
    "ModeDrive",
    "ModuleTargets",
    "MotorConfig",
    "OdometryConfig",
    "Robot",
    "RobotConfig",
    "RobotPlant",
    "SonarConfig",
    "SteeringConfig",
    "SteeringController",
    "ThermalConfig",
    "body_from_world",
    "choose_angle",
    "constant_orientation_mode",
    "desaturate",
    "forward_kinematics",
    "geometry_of",
    "icr_of_twist",
    "module_targets",
    "p_steer_rate",
    "pivot_velocities",
    "rotating_body_mode",
    "straight_mode",
    "twist_about_point",
    "twist_from_icr",
    "wheel_currents_a",
    "wheel_speeds",
]
