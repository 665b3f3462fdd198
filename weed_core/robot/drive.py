"""The drive loop: a body twist command in, six wheel commands out, and the whole robot.

:class:`DriveController` is what runs on the robot's Gumstix every control step:

1. module targets from the commanded twist (inverse kinematics, flip with hysteresis against
   the measured potentiometer angles);
2. steering rates from the target and measured angles (P law or PID, saturated), plus the
   target angle's own rate as feed-forward;
3. each module's drive speed is the commanded pivot velocity projected on the module's
   *measured* axis (so a module still turning does not push the body the wrong way), and its
   wheels get ``s -/+ (D/2)(w + steer_rate)``: the paper's "vector sum" of drive and steering;
4. all six are desaturated together to ``speed_limit_factor * max_wheel_speed_mps``
   (the paper's ``V_max = k v_max``; the caller passes sonar k times the derating factor).

:class:`Robot` joins a controller, the plant and the driver thermal model for the simulator.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Final, NamedTuple

from weed_core.robot.config import RobotConfig
from weed_core.robot.kinematics import (
    BodyTwist,
    Bool3,
    Float3,
    Float6,
    desaturate,
    geometry_of,
    module_command,
    module_targets,
)
from weed_core.robot.plant import RobotPlant
from weed_core.robot.steering import SteeringController
from weed_core.robot.thermal import DriverThermal

_MAX_FEEDFORWARD_JUMP_RAD: Final = 0.5  # a bigger step between targets is a flip, not a rate


class DriveOutput(NamedTuple):
    """What one control step commands.

    ``wheel_commands_mps`` v1..v6 (left, right per module) after desaturation;
    ``target_angles_rad`` and ``target_speeds_mps`` per module (speed signed along the target);
    ``steer_rates_radps`` relative to the body, CCW (scaled by ``k`` like the wheels);
    ``flipped`` per module; ``k`` the desaturation factor (1 when nothing saturated).
    """

    wheel_commands_mps: Float6
    target_angles_rad: Float3
    target_speeds_mps: Float3
    steer_rates_radps: Float3
    flipped: Bool3
    k: float


_new_output = tuple.__new__  # skips the NamedTuple's Python-level __new__

# DriveOutput's fields as a plain tuple: compiled, a C struct (the NamedTuple boxes each float).
OutputTuple = tuple[Float6, Float3, Float3, Float3, Bool3, float]


class DriveController:
    """Turn body-twist commands and measured module angles into six wheel commands."""

    __slots__ = (
        "_feedforward",
        "_geometry",
        "_has_last",
        "_last_flipped",
        "_last_targets",
        "_last_wheels",
        "_lead_max_mps",
        "_lead_s",
        "_steering",
    )

    def __init__(self, config: RobotConfig) -> None:
        self._geometry = geometry_of(config)
        self._steering = SteeringController(config.steering)
        self._feedforward = config.steering.target_rate_feedforward
        # The last step's targets, flips and wheel commands (none yet while _has_last is
        # False): plain tuples, not Optional ones, which compiled code would box.
        self._has_last = False
        self._last_targets: Float3 = (0.0, 0.0, 0.0)
        self._last_flipped: Bool3 = (False, False, False)
        self._lead_s = config.motor.time_constant_s if config.motor.lag_compensation else 0.0
        self._lead_max_mps = config.motor.time_constant_s * config.motor.max_accel_mps2
        self._last_wheels: Float6 = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)

    def reset(self) -> None:
        """Forget the steering history (after a stop, a shutdown or a teleport)."""
        self._steering.reset()
        self._has_last = False

    def step(
        self,
        vx_mps: float,
        vy_mps: float,
        w_radps: float,
        measured_angles_rad: Sequence[float],
        dt_s: float,
        speed_limit_factor: float = 1.0,
        braked: Sequence[bool] = (False, False, False),
    ) -> DriveOutput:
        """Return the wheel commands for a body-frame twist (m/s, m/s, rad/s CCW).

        A ``braked`` module is not steered (its wheels turn with the body); it still drives
        along its locked axis.
        """
        m, b = measured_angles_rad, braked
        m3, b3 = (m[0], m[1], m[2]), (b[0], b[1], b[2])
        out = self.command(vx_mps, vy_mps, w_radps, m3, dt_s, speed_limit_factor, b3)
        return _new_output(DriveOutput, out)

    def command(
        self,
        vx_mps: float,
        vy_mps: float,
        w_radps: float,
        measured_angles_rad: Float3,
        dt_s: float,
        speed_limit_factor: float,
        braked: Bool3,
    ) -> OutputTuple:
        """Return :meth:`step`'s output as a plain tuple (what :class:`Robot` steps with)."""
        g = self._geometry
        px, py = g.pivots_x_m, g.pivots_y_m
        lim, hys = g.angle_limit_rad, g.flip_hysteresis_rad
        m0, m1, m2 = measured_angles_rad
        a0, f0, s0, v0 = module_command(
            vx_mps - w_radps * py[0], vy_mps + w_radps * px[0], m0, lim, hys
        )
        a1, f1, s1, v1 = module_command(
            vx_mps - w_radps * py[1], vy_mps + w_radps * px[1], m1, lim, hys
        )
        a2, f2, s2, v2 = module_command(
            vx_mps - w_radps * py[2], vy_mps + w_radps * px[2], m2, lim, hys
        )
        t3: Float3 = (a0, a1, a2)
        f3: Bool3 = (f0, f1, f2)
        last = self._last_targets
        ff0 = ff1 = ff2 = 0.0
        if self._feedforward and self._has_last and dt_s > 0.0:
            # Unrolled (as below): the loops' indexing was a fifth of this step.
            lf = self._last_flipped
            jump = _MAX_FEEDFORWARD_JUMP_RAD
            d = t3[0] - last[0]
            if f3[0] == lf[0] and abs(d) < jump:
                ff0 = d / dt_s
            d = t3[1] - last[1]
            if f3[1] == lf[1] and abs(d) < jump:
                ff1 = d / dt_s
            d = t3[2] - last[2]
            if f3[2] == lf[2] and abs(d) < jump:
                ff2 = d / dt_s
        self._last_targets, self._last_flipped = t3, f3
        rates = self._steering.rates(t3, (m0, m1, m2), dt_s, (ff0, ff1, ff2))
        if braked[0] or braked[1] or braked[2]:
            rates = (
                0.0 if braked[0] else rates[0],
                0.0 if braked[1] else rates[1],
                0.0 if braked[2] else rates[2],
            )
        h = g.half_track_m
        d0 = h * (w_radps + rates[0])
        d1 = h * (w_radps + rates[1])
        d2 = h * (w_radps + rates[2])
        wheels: Float6 = (s0 - d0, s0 + d0, s1 - d1, s1 + d1, s2 - d2, s2 + d2)
        limit = max(0.0, speed_limit_factor) * g.max_wheel_speed_mps
        wheels, k = desaturate(wheels, limit)
        if k < 1.0:
            rates = (rates[0] * k, rates[1] * k, rates[2] * k)
        last_w = self._last_wheels
        had_last = self._has_last
        self._last_wheels = wheels
        self._has_last = True
        if self._lead_s > 0.0 and had_last and dt_s > 0.0:
            # The motors lag their commands by a first-order tau: lead by tau * rate so the
            # wheels meet the twist instead of trailing it (bounded: a flip is not a rate).
            wheels = _lead(wheels, last_w, self._lead_s / dt_s, self._lead_max_mps, limit)
        return wheels, t3, (v0, v1, v2), rates, f3, k


def _lead(wanted: Float6, last: Float6, gain: float, cap: float, limit: float) -> Float6:
    """Return ``wanted`` led by ``gain * (wanted - last)``, the lead capped, within +-limit."""
    w, p = wanted, last
    return (
        _led(w[0], p[0], gain, cap, limit),
        _led(w[1], p[1], gain, cap, limit),
        _led(w[2], p[2], gain, cap, limit),
        _led(w[3], p[3], gain, cap, limit),
        _led(w[4], p[4], gain, cap, limit),
        _led(w[5], p[5], gain, cap, limit),
    )


def _led(wanted: float, last: float, gain: float, cap: float, limit: float) -> float:
    """Return one wheel's command led by ``gain`` times its change, lead within +-cap."""
    d = gain * (wanted - last)
    c = wanted + (cap if d > cap else (-cap if d < -cap else d))
    return limit if c > limit else (-limit if c < -limit else c)


class Robot:
    """Controller, plant and driver heating stepped together; what the simulator drives.

    The potentiometer readings fed to the controller are the plant's true module angles unless
    the caller passes its own (noisy) ones. A driver shutdown stops all six wheels (commands 0)
    until the drivers cool; ``derate_factor`` multiplies the wheel speed limit.
    """

    __slots__ = ("_has_out", "_out", "config", "controller", "plant", "thermal")

    def __init__(
        self,
        config: RobotConfig | None = None,
        x_m: float = 0.0,
        y_m: float = 0.0,
        yaw_rad: float = 0.0,
        module_angles_rad: Float3 = (0.0, 0.0, 0.0),
    ) -> None:
        self.config = config if config is not None else RobotConfig()
        self.controller = DriveController(self.config)
        self.plant = RobotPlant(self.config, x_m, y_m, yaw_rad, module_angles_rad)
        self.thermal = DriverThermal(self.config)
        # The last step's output as a plain tuple (built as a DriveOutput only when read).
        self._has_out = False
        self._out: OutputTuple = (
            (0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
            (0.0, 0.0, 0.0),
            (0.0, 0.0, 0.0),
            (0.0, 0.0, 0.0),
            (False, False, False),
            1.0,
        )

    @property
    def last_output(self) -> DriveOutput | None:
        """What the controller commanded in the last step (None before the first)."""
        return _new_output(DriveOutput, self._out) if self._has_out else None

    def target_angles_rad(self) -> Float3:
        """The module angles the last step commanded (the plant's angles before the first)."""
        if self._has_out:
            return self._out[1]
        return self.plant.module_angles_rad

    def start_rolling(self, vx_mps: float, vy_mps: float, w_radps: float) -> None:
        """Set modules and wheels as if the robot were already following this twist."""
        targets = module_targets(self.config, vx_mps, vy_mps, w_radps)
        self.plant.module_angles_rad = targets.angles_rad
        h = geometry_of(self.config).half_track_m
        s0, s1, s2 = targets.speeds_mps
        hw = h * w_radps
        self.plant.wheel_speeds_mps = (s0 - hw, s0 + hw, s1 - hw, s1 + hw, s2 - hw, s2 + hw)
        # Give the controller the history it would have (last targets, last wheel commands),
        # so the first real step has its feed-forward and lead and no start-up kick.
        self.controller.reset()
        self.controller.step(vx_mps, vy_mps, w_radps, targets.angles_rad, self.config.dt_s)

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
        """Run one control step with a body-frame twist command; return the plant's twist."""
        p = self.plant
        m = p.module_angles_rad if measured_angles_rad is None else measured_angles_rad
        if thermal:
            speed_limit_factor *= self.thermal.derate_factor
        self.act(vx_mps, vy_mps, w_radps, dt_s, speed_limit_factor, (m[0], m[1], m[2]))
        if thermal:
            self.thermal.step(p.wheel_speeds_mps, dt_s)
        return p.twist

    def act(
        self,
        vx_mps: float,
        vy_mps: float,
        w_radps: float,
        dt_s: float,
        speed_limit_factor: float,
        measured_angles_rad: Float3,
    ) -> None:
        """Run the controller and the plant for one step, without heating the drivers.

        :meth:`step` without its result and its thermal step: the simulator's loop heats the
        drivers itself and reads the plant's state directly (no BodyTwist is built).
        """
        p = self.plant
        out = self.controller.command(
            vx_mps, vy_mps, w_radps, measured_angles_rad, dt_s, speed_limit_factor, p.brakes
        )
        self._out = out
        self._has_out = True
        p.advance(out[0], dt_s)
