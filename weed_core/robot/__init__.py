"""The robot: configuration, kinematics, module control, plant and motor-driver heating."""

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

__all__ = [
    "CameraConfig",
    "CompassConfig",
    "GpsConfig",
    "MotorConfig",
    "OdometryConfig",
    "RobotConfig",
    "SonarConfig",
    "SteeringConfig",
    "ThermalConfig",
]
