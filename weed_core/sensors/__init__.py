"""Sensors against the world: GPS, compass and gyro, odometry, the sonar ring and the camera."""

from weed_core.sensors.camera import Camera
from weed_core.sensors.gps import Gps
from weed_core.sensors.imu import Compass, Gyro
from weed_core.sensors.noise import Noise
from weed_core.sensors.odometry import Odometry
from weed_core.sensors.sonar import SonarRing

__all__ = ["Camera", "Compass", "Gps", "Gyro", "Noise", "Odometry", "SonarRing"]
