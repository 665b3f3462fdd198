"""Module steering control: the paper's P law (eq. 2-4), saturated, with a PID option.

The paper writes the law as ``omega_mod = Kp (theta_d - theta_a) * omega_mod_max`` with a
dimensionless ``Kp``; here the gain is ``kp_per_s`` (steering rate per radian of error, 1/s),
i.e. ``kp_per_s = Kp * omega_mod_max``, and the result is clamped to ``+-max_rate_radps``, the
module's maximum turn rate relative to the body. The rate is realised through the wheel speed
difference (:func:`weed_core.robot.kinematics.wheel_speeds`), which is the paper's eq. 3-4: the
steering component ``-/+ (D/2) * rate`` is added to each wheel's drive component.

An optional feed-forward term (the target angle's own rate) lets a module follow a turning
target without the P law's lag; the paper computes the same from "the internal clock ... along
with the requested omega".
"""

from __future__ import annotations

from weed_core.robot.config import SteeringConfig

Float3 = tuple[float, float, float]


def p_steer_rate(
    target_rad: float,
    measured_rad: float,
    kp_per_s: float,
    max_rate_radps: float,
    feedforward_radps: float = 0.0,
) -> float:
    """Return the steering rate (rad/s, CCW, relative to the body) of the saturated P law."""
    rate = kp_per_s * (target_rad - measured_rad) + feedforward_radps
    if rate > max_rate_radps:
        return max_rate_radps
    if rate < -max_rate_radps:
        return -max_rate_radps
    return rate


class SteeringController:
    """Steering rates for the three modules from target and measured angles.

    ``mode == "p"`` is the paper's law; ``"pid"`` adds an integral (clamped so it alone cannot
    exceed the rate limit: anti-windup) and a derivative on the measurement (so a target step
    does not kick).
    """

    __slots__ = ("_config", "_integral", "_kp", "_last_measured", "_p_law", "_vmax")

    def __init__(self, config: SteeringConfig) -> None:
        self._config = config
        # Plain floats read every step: a pydantic model's attributes are Python lookups.
        self._kp, self._vmax = config.kp_per_s, config.max_rate_radps
        self._p_law = config.mode == "p"
        self._integral = [0.0, 0.0, 0.0]
        self._last_measured: list[float] | None = None

    def reset(self) -> None:
        """Forget the integral and derivative history."""
        self._integral = [0.0, 0.0, 0.0]
        self._last_measured = None

    def rates(
        self,
        targets_rad: Float3,
        measured_rad: Float3,
        dt_s: float,
        feedforward_radps: Float3 = (0.0, 0.0, 0.0),
    ) -> Float3:
        """Return the three steering rates for this control step."""
        kp, vmax = self._kp, self._vmax
        if self._p_law:
            # p_steer_rate inlined (three calls were most of the cost of this method).
            r0 = kp * (targets_rad[0] - measured_rad[0]) + feedforward_radps[0]
            r1 = kp * (targets_rad[1] - measured_rad[1]) + feedforward_radps[1]
            r2 = kp * (targets_rad[2] - measured_rad[2]) + feedforward_radps[2]
            return (
                vmax if r0 > vmax else (-vmax if r0 < -vmax else r0),
                vmax if r1 > vmax else (-vmax if r1 < -vmax else r1),
                vmax if r2 > vmax else (-vmax if r2 < -vmax else r2),
            )
        c = self._config
        last = self._last_measured
        out = [0.0, 0.0, 0.0]
        i_max = vmax / c.ki_per_s2 if c.ki_per_s2 > 0.0 else 0.0
        for i in range(3):
            err = targets_rad[i] - measured_rad[i]
            integral = self._integral[i] + err * dt_s
            integral = max(-i_max, min(i_max, integral))
            self._integral[i] = integral
            d_meas = 0.0 if last is None or dt_s <= 0.0 else (measured_rad[i] - last[i]) / dt_s
            rate = kp * err + c.ki_per_s2 * integral - c.kd * d_meas + feedforward_radps[i]
            out[i] = max(-vmax, min(vmax, rate))
        self._last_measured = [measured_rad[0], measured_rad[1], measured_rad[2]]
        return (out[0], out[1], out[2])
