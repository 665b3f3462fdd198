"""The robot as a physical plant: six motors, three free module pivots, a body on the ground.

Each control step (:meth:`RobotPlant.step`):

1. every wheel speed follows its command as a first-order lag (``motor.time_constant_s``), its
   change limited by ``motor.max_accel_mps2`` and its value by ``max_wheel_speed_mps``;
2. the body twist is the least-squares fit to the six wheel speeds and the three module angles
   (:func:`~weed_core.robot.kinematics.forward_kinematics`); the residual is the slip;
3. each module turns relative to the body at ``(v_R - v_L)/D - w``: its wheels' yaw rate less
   the body's. A braked module (paper, section 3) or one pushing against its +-90 deg stop does
   not turn; its wheels' yaw rate then says something about the body's, so its yaw-rate row joins
   the fit;
4. the pose integrates the twist in the world (ENU, yaw CCW from east) with the mid-step
   heading, which is exact for a constant twist to second order.
"""

from __future__ import annotations

import math

from weed_core.robot.config import RobotConfig
from weed_core.robot.kinematics import (
    BodyTwist,
    Bool3,
    Float3,
    Float6,
    fit_rolling,
    forward_kinematics,
    geometry_of,
)


class RobotPlant:
    """State of the simulated robot, advanced by wheel-speed commands.

    Attributes (read them; change them only through the methods or at set-up)
    ----------
    x_m, y_m, yaw_rad : float
        Body pose in the local ENU frame (yaw CCW from +x/east).
    module_angles_rad : tuple of 3 floats
        Module angles relative to the body (the potentiometer truth), within +-limit.
    wheel_speeds_mps : tuple of 6 floats
        Wheel surface speeds v1..v6 (left, right per module).
    brakes : tuple of 3 bools
        A braked module holds its angle (:meth:`set_brake`).
    vx_mps, vy_mps, w_radps, slip_mps : float
        The body twist (body frame) and slip of the last step; :attr:`twist` as a
        :class:`BodyTwist`.
    steer_rates_radps : tuple of 3 floats
        Module rates relative to the body during the last step.

    The state is held in plain floats and tuples of floats, not lists or NamedTuples: compiled,
    those are C values, where a list element or a NamedTuple field is a boxed Python float.
    """

    __slots__ = (
        "_alpha_dt",
        "_geometry",
        "_max_dv_per_s",
        "_tau_s",
        "brakes",
        "module_angles_rad",
        "slip_mps",
        "steer_rates_radps",
        "vx_mps",
        "vy_mps",
        "w_radps",
        "wheel_speeds_mps",
        "x_m",
        "y_m",
        "yaw_rad",
    )

    def __init__(
        self,
        config: RobotConfig,
        x_m: float = 0.0,
        y_m: float = 0.0,
        yaw_rad: float = 0.0,
        module_angles_rad: Float3 = (0.0, 0.0, 0.0),
        wheel_speeds_mps: Float6 = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    ) -> None:
        self._geometry = geometry_of(config)
        lim = self._geometry.angle_limit_rad
        if any(abs(a) > lim for a in module_angles_rad):
            raise ValueError(f"module angles {module_angles_rad} outside +-{lim} rad")
        self._tau_s = config.motor.time_constant_s
        self._max_dv_per_s = config.motor.max_accel_mps2
        self._alpha_dt = (-1.0, 0.0)  # (dt, 1 - exp(-dt/tau)) cached for the last dt
        self.x_m, self.y_m, self.yaw_rad = x_m, y_m, yaw_rad
        a, v = module_angles_rad, wheel_speeds_mps
        self.module_angles_rad: Float3 = (a[0], a[1], a[2])
        self.wheel_speeds_mps: Float6 = (v[0], v[1], v[2], v[3], v[4], v[5])
        self.brakes: Bool3 = (False, False, False)
        self.steer_rates_radps: Float3 = (0.0, 0.0, 0.0)
        self.vx_mps = self.vy_mps = self.w_radps = self.slip_mps = 0.0

    @property
    def twist(self) -> BodyTwist:
        """The body twist (body frame, m/s and rad/s CCW) and slip of the last step."""
        return BodyTwist(self.vx_mps, self.vy_mps, self.w_radps, self.slip_mps)

    def set_brake(self, module: int, on: bool) -> None:
        """Lock (or release) module ``module`` (0-based) at its current angle."""
        b = [self.brakes[0], self.brakes[1], self.brakes[2]]
        b[module] = on
        self.brakes = (b[0], b[1], b[2])

    def step(self, wheel_commands_mps: Float6, dt_s: float) -> BodyTwist:
        """Advance by ``dt_s`` with six wheel-speed commands; return the body twist used."""
        self.advance(wheel_commands_mps, dt_s)
        return self.twist

    def advance(self, wheel_commands_mps: Float6, dt_s: float) -> None:
        """Advance by ``dt_s`` with six wheel-speed commands (:meth:`step` without its result)."""
        g = self._geometry
        if dt_s != self._alpha_dt[0]:
            self._alpha_dt = (dt_s, 1.0 - math.exp(-dt_s / self._tau_s))
        alpha = self._alpha_dt[1]
        dv_max = self._max_dv_per_s * dt_s
        vmax = g.max_wheel_speed_mps
        c0, c1, c2, c3, c4, c5 = wheel_commands_mps
        v0, v1, v2, v3, v4, v5 = self.wheel_speeds_mps
        v0 = _lag(c0, v0, alpha, dv_max, vmax)
        v1 = _lag(c1, v1, alpha, dv_max, vmax)
        v2 = _lag(c2, v2, alpha, dv_max, vmax)
        v3 = _lag(c3, v3, alpha, dv_max, vmax)
        v4 = _lag(c4, v4, alpha, dv_max, vmax)
        v5 = _lag(c5, v5, alpha, dv_max, vmax)
        wheels = (v0, v1, v2, v3, v4, v5)
        self.wheel_speeds_mps = wheels
        p0, p1, p2 = angles = self.module_angles_rad
        h2 = 2.0 * g.half_track_m
        lim = g.angle_limit_rad
        y0, y1, y2 = (v1 - v0) / h2, (v3 - v2) / h2, (v5 - v4) / h2  # wheel-pair yaw rates
        vx, vy, w, slip = fit_rolling(g, wheels, angles)
        b0, b1, b2 = self.brakes
        if (
            b0
            or b1
            or b2
            or p0 >= lim
            or p0 <= -lim
            or p1 >= lim
            or p1 <= -lim
            or p2 >= lim
            or p2 <= -lim
        ):
            # A module is locked when braked or when its wheels drive it into the stop; the
            # stops are checked only for a module at one (most steps have none, nor a brake).
            wheel_yaw = (y0, y1, y2)
            phi = [p0, p1, p2]
            locked = [b0, b1, b2]
            for i in range(3):
                angle = phi[i]
                if not locked[i] and (angle >= lim or angle <= -lim):
                    rate = wheel_yaw[i] - w
                    if (angle >= lim and rate > 0.0) or (angle <= -lim and rate < 0.0):
                        locked[i] = True
            if locked[0] or locked[1] or locked[2]:
                vx, vy, w, slip = forward_kinematics(
                    g, wheels, angles, (0.0, 0.0, 0.0), (locked[0], locked[1], locked[2])
                )
            rates = [0.0, 0.0, 0.0]
            for i in range(3):
                if not locked[i]:
                    rates[i], phi[i] = _turn(phi[i], wheel_yaw[i] - w, lim, dt_s)
            self.steer_rates_radps = (rates[0], rates[1], rates[2])
            self.module_angles_rad = (phi[0], phi[1], phi[2])
        else:
            # No brake and no module at a stop: each angle integrates its rate, clamped.
            r0, a0 = _turn(p0, y0 - w, lim, dt_s)
            r1, a1 = _turn(p1, y1 - w, lim, dt_s)
            r2, a2 = _turn(p2, y2 - w, lim, dt_s)
            self.steer_rates_radps = (r0, r1, r2)
            self.module_angles_rad = (a0, a1, a2)
        yaw_mid = self.yaw_rad + 0.5 * w * dt_s
        c, s = math.cos(yaw_mid), math.sin(yaw_mid)
        self.x_m += (vx * c - vy * s) * dt_s
        self.y_m += (vx * s + vy * c) * dt_s
        self.yaw_rad += w * dt_s
        self.vx_mps, self.vy_mps, self.w_radps, self.slip_mps = vx, vy, w, slip

    def module_positions_m(self) -> tuple[Float3, Float3]:
        """Return the module pivots in the world (ENU metres) as (xs, ys)."""
        g = self._geometry
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        px, py = g.pivots_x_m, g.pivots_y_m
        x, y = self.x_m, self.y_m
        return (
            (x + c * px[0] - s * py[0], x + c * px[1] - s * py[1], x + c * px[2] - s * py[2]),
            (y + s * px[0] + c * py[0], y + s * px[1] + c * py[1], y + s * px[2] + c * py[2]),
        )


def _lag(command: float, speed: float, alpha: float, dv_max: float, vmax: float) -> float:
    """Return a wheel's next speed: a first-order lag to its command (within +-vmax), rate-limited.

    ``alpha`` is ``1 - exp(-dt/tau)`` and ``dv_max`` the largest change in one step, m/s.
    """
    c = vmax if command > vmax else (-vmax if command < -vmax else command)
    dv = (c - speed) * alpha
    return speed + (dv_max if dv > dv_max else (-dv_max if dv < -dv_max else dv))


def _turn(angle: float, rate: float, lim: float, dt_s: float) -> tuple[float, float]:
    """Return a free module's (rate, new angle) after ``dt_s``, stopped at +-lim."""
    a = angle + rate * dt_s
    if a > lim:
        return (lim - angle) / dt_s, lim
    if a < -lim:
        return (-lim - angle) / dt_s, -lim
    return rate, a
