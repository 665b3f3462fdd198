"""Robot configuration: every number of the DESIGN table, with units in the field names.

All values are SI. Angles are radians unless the name says ``_deg``. The body frame is x forward
(towards module 1), y left, z up; angles are counter-clockwise positive.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator


class _Frozen(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)


class SteeringConfig(_Frozen):
    """Module steering controller (paper eq. 2-4): a P law, or PID, on the potentiometer error."""

    mode: Literal["p", "pid"] = "p"
    kp_per_s: float = Field(15.0, gt=0, description="steering rate per radian of angle error, 1/s")
    ki_per_s2: float = Field(0.0, ge=0, description="integral gain (pid mode), 1/s^2")
    kd: float = Field(0.0, ge=0, description="derivative gain (pid mode), dimensionless")
    max_rate_radps: float = Field(
        6.0, gt=0, description="maximum module steering rate relative to the body, rad/s"
    )
    target_rate_feedforward: bool = Field(
        True, description="add the target angle's own rate (finite difference) to the P law"
    )
    flip_hysteresis_rad: float = Field(
        math.radians(10.0),
        ge=0,
        description="how far past +-90 deg a target may go before the module flips, rad",
    )


class MotorConfig(_Frozen):
    """Drive motors as a first-order lag with an acceleration limit."""

    time_constant_s: float = Field(0.05, gt=0, description="first-order lag of wheel speed, s")
    max_accel_mps2: float = Field(6.0, gt=0, description="wheel surface acceleration limit, m/s^2")
    lag_compensation: bool = Field(
        True,
        description="command each wheel ahead by time_constant_s times its rate of change (lead)",
    )


class ThermalConfig(_Frozen):
    """Motor-driver (Devantech MD03) thermal model; all values are documented assumptions."""

    ambient_c: float = Field(20.0, description="ambient temperature, deg C")
    heat_per_amp2_w: float = Field(
        0.9, ge=0, description="driver heat per squared motor current (on-resistance), W/A^2"
    )
    idle_heat_w: float = Field(0.3, ge=0, description="quiescent driver dissipation, W")
    thermal_resistance_kpw: float = Field(
        14.0, gt=0, description="driver to ambient thermal resistance, K/W"
    )
    heat_capacity_jpk: float = Field(
        85.0, gt=0, description="driver and heat-sink heat capacity, J/K"
    )
    derate_steps: tuple[tuple[float, float], ...] = Field(
        ((70.0, 0.8), (80.0, 0.6), (90.0, 0.4), (100.0, 0.2)),
        description="(temperature deg C, power factor) steps, rising; factor applies at or above",
    )
    shutdown_c: float = Field(110.0, description="driver shuts down at or above, deg C")
    hysteresis_c: float = Field(
        3.0, ge=0, description="a step (or shutdown) clears this far below its threshold, K"
    )
    rolling_resistance: float = Field(
        0.15, ge=0, description="rolling resistance coefficient on rough ground (120 mm wheels)"
    )
    rough_drag_per_mps: float = Field(
        0.25,
        ge=0,
        description="extra resistance coefficient per m/s of wheel speed: bump losses, 1/(m/s)",
    )
    torque_constant_nmpa: float = Field(
        0.0302, gt=0, description="motor torque constant (Maxon RE40 24 V), N m/A"
    )
    gear_ratio: float = Field(15.0, gt=0, description="gearbox reduction")
    gear_efficiency: float = Field(0.8, gt=0, le=1, description="gearbox efficiency")

    @model_validator(mode="after")
    def _steps_rise(self) -> ThermalConfig:
        temps = [t for t, _ in self.derate_steps]
        if temps != sorted(temps):
            raise ValueError("derate_steps temperatures must rise")
        if any(not 0 < f <= 1 for _, f in self.derate_steps):
            raise ValueError("derate_steps factors must be in (0, 1]")
        if temps and self.shutdown_c <= temps[-1]:
            raise ValueError("shutdown_c must be above the last derate step")
        return self


class SonarConfig(_Frozen):
    """Six Devantech SRF02 sonars around the body, fired in turn."""

    count: int = Field(6, ge=0, le=16)
    min_range_m: float = Field(0.16, ge=0)
    max_range_m: float = Field(6.0, gt=0)
    beam_width_deg: float = Field(55.0, gt=0, lt=180, description="full cone angle (assumed)")
    ranging_time_s: float = Field(0.065, gt=0, description="one ranging; sensors fire in turn")
    rays_per_beam: int = Field(7, ge=1, le=64)
    noise_sigma_m: float = Field(0.02, ge=0)
    first_mount_deg: float = Field(0.0, description="bearing of sonar 1 from body +x, CCW")


class GpsConfig(_Frozen):
    """GPS receiver: white noise plus a first-order Gauss-Markov bias per axis."""

    rate_hz: float = Field(4.0, gt=0)
    sigma_m: float = Field(2.0, ge=0, description="white noise per axis, m")
    bias_sigma_m: float = Field(1.5, ge=0, description="steady-state bias sigma per axis, m")
    bias_tau_s: float = Field(60.0, gt=0, description="bias correlation time, s")


class CompassConfig(_Frozen):
    """Xsens compass and gyro."""

    rate_hz: float = Field(10.0, gt=0)
    sigma_deg: float = Field(2.0, ge=0)
    bias_deg: float = Field(3.0, description="constant heading bias, deg")
    gyro_sigma_radps: float = Field(0.005, ge=0)
    gyro_bias_radps: float = Field(0.002)


class OdometryConfig(_Frozen):
    """Wheel encoders and module potentiometers."""

    wheel_speed_sigma_frac: float = Field(0.02, ge=0, description="relative wheel-speed noise")
    pot_sigma_rad: float = Field(math.radians(0.5), ge=0)


class CameraConfig(_Frozen):
    """Sony HQ1 bullet camera fixed to the body, looking along +x."""

    hfov_deg: float = Field(60.0, gt=0, lt=180)
    width_px: int = Field(640, gt=0, description="horizontal resolution across hfov_deg")
    identify_px: float = Field(
        12.0, gt=0, description="Johnson: pixels across sqrt(size*height) to identify"
    )
    detect_px: float = Field(
        2.0, gt=0, description="Johnson: pixels across sqrt(size*height) to detect"
    )
    identify_range_m: float = Field(
        200.0,
        gt=0,
        description="nothing further is identified or detected, whatever its size (the lens)",
    )
    frame_step_deg: float = Field(15.0, gt=0, description="scan frame every this many degrees")


class RobotConfig(_Frozen):
    """Every number of the robot, defaults from DESIGN.md; load and dump as JSON."""

    triangle_side_m: float = Field(0.4, gt=0, description="side of the module-pivot triangle")
    wheel_diameter_m: float = Field(0.12, gt=0)
    module_track_m: float = Field(0.15, gt=0, description="D_mod: wheel spacing inside a module")
    module_angle_limit_rad: float = Field(
        math.pi / 2, gt=0, le=math.pi, description="module angle range is +-this, rad"
    )
    max_wheel_speed_mps: float = Field(2.9, gt=0)
    conservative_speed_mps: float = Field(0.8, gt=0)
    maximum_speed_mps: float = Field(2.0, gt=0)
    max_body_accel_mps2: float = Field(1.0, gt=0, description="blend acceleration, m/s^2")
    max_body_rate_radps: float = Field(1.5, gt=0, description="body yaw-rate limit, rad/s")
    mass_kg: float = Field(15.0, gt=0)
    control_rate_hz: float = Field(50.0, gt=0)
    steering: SteeringConfig = SteeringConfig()
    motor: MotorConfig = MotorConfig()
    thermal: ThermalConfig = ThermalConfig()
    sonar: SonarConfig = SonarConfig()
    gps: GpsConfig = GpsConfig()
    compass: CompassConfig = CompassConfig()
    odometry: OdometryConfig = OdometryConfig()
    camera: CameraConfig = CameraConfig()

    @property
    def pivot_radius_m(self) -> float:
        """Distance of each module pivot from the centroid (0.2309 m for a 0.4 m triangle)."""
        return self.triangle_side_m / math.sqrt(3.0)

    @property
    def module_pivots_m(self) -> tuple[tuple[float, float], ...]:
        """Module pivots (x, y) in the body frame, metres: 1 forward, 2 at +120, 3 at -120 deg."""
        r = self.pivot_radius_m
        angles = (0.0, 2.0 * math.pi / 3.0, -2.0 * math.pi / 3.0)
        return tuple((r * math.cos(a), r * math.sin(a)) for a in angles)

    def drivable_speed_mps(self, speed_mps: float) -> float:
        """Return the cruise speed the navigator drives for a planned one: at most the maximum.

        A plan may ask for more (a waypoint's 5 m/s); the robot drives ``maximum_speed_mps``,
        and the estimate, the checks and the simulator all use this one figure.
        """
        return min(speed_mps, self.maximum_speed_mps)

    @property
    def dt_s(self) -> float:
        """Control period, s."""
        return 1.0 / self.control_rate_hz

    def to_json(self, indent: int | None = 2) -> str:
        """Dump every field as JSON."""
        return self.model_dump_json(indent=indent)

    @classmethod
    def from_json(cls, text: str | bytes) -> RobotConfig:
        """Load a configuration; missing fields take their defaults."""
        return cls.model_validate_json(text)

    @classmethod
    def from_file(cls, path: str | Path) -> RobotConfig:
        """Load a configuration from a JSON file."""
        return cls.from_json(Path(path).read_bytes())

    def with_overrides(self, overrides: dict[str, Any]) -> RobotConfig:
        """Return a copy with a nested dict of overrides merged in, validated again."""
        merged = _deep_merge(self.model_dump(), overrides)
        return RobotConfig.model_validate(merged)


def _deep_merge(base: dict[str, Any], extra: dict[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in extra.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _deep_merge(out[key], value)
        else:
            out[key] = value
    return out
