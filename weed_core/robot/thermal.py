"""Motor-driver heating and graded derating (paper, section 6, lesson ii).

In the finale the team set maximum speed and the six Devantech MD03 drivers overheated; the
paper's lesson is to monitor driver temperature "in many discrete steps to allow the vehicle
controller to continue operation (albeit at a reduced power requirement)". This model gives the
simulator that behaviour. Every number is an assumption (``ThermalConfig``), chosen so that
sustained maximum speed (2.0 m/s) on rough ground reaches the first derating step (70 C) in about
15 minutes and conservative speed (0.8 m/s) settles well below it:

* load per wheel: a sixth of the 15 kg robot's rolling resistance on rough ground, with a
  coefficient that grows with speed (``rolling_resistance + rough_drag_per_mps * |v|``: bumps
  cost more energy per metre the faster they are hit), plus a sixth of the mass times the wheel's
  acceleration;
* motor current: wheel torque ``F * r_wheel`` through the 15:1 gearbox (efficiency 0.8) and the
  RE40's torque constant (0.0302 N m/A);
* driver dissipation: ``idle_heat_w + heat_per_amp2_w * I^2`` (a lumped figure for conduction
  and switching losses of an old H-bridge in a closed body);
* one thermal mass per driver, ``heat_capacity_jpk``, losing heat to ambient through
  ``thermal_resistance_kpw``; the current's square is summed over every control step and
  applied as the mean dissipation of the span (see :class:`DriverThermal`).

With the defaults: at 2.0 m/s the current is about 2.6 A, the dissipation 6.5 W and the
temperature would settle near 112 C (time constant 20 min); at 0.8 m/s about 1.4 A, 2.1 W, 50 C.
Measured in the closed loop (``tests/robot/test_robot_thermal.py``): driving straight at 2.0 m/s the
first step (70 C) comes after 15.6 min; at 1.5 m/s after 33 min; at 1.2 m/s the drivers settle
near 64 C and at 0.8 m/s near 48 C, so neither derates. Turning, strafing on rough ground and
braking are not modelled beyond their wheel accelerations.

Derating: each driver has a level, raised when its temperature reaches the next
``derate_steps`` threshold and lowered only when it falls ``hysteresis_c`` below it (so the
factor does not chatter at a threshold); at ``shutdown_c`` the driver stops (factor 0) until it
cools below ``shutdown_c - hysteresis_c``. The robot's factor is the lowest of the six.
"""

from __future__ import annotations

import math
from typing import Final

from weed_core.robot.config import RobotConfig
from weed_core.robot.kinematics import Float6

GRAVITY_MPS2: Final = 9.80665
_ROLL_SMOOTH_MPS: Final = 0.02  # rolling resistance fades in over this speed (no force at rest)


def motor_current_a(
    v_mps: float, accel_mps2: float, share_kg: float, c0: float, c1: float, amps_per_n: float
) -> float:
    """Return one motor's current (A) at wheel speed ``v_mps`` and acceleration ``accel_mps2``.

    ``c0 + c1 * |v|`` is the rolling-resistance force per kg (g times the coefficient), faded in
    over the first 2 cm/s so that a wheel at rest draws nothing; ``amps_per_n`` turns wheel
    force into motor current. The simulator and :func:`wheel_currents_a` both call this.
    """
    speed = v_mps if v_mps >= 0.0 else -v_mps
    direction = v_mps / _ROLL_SMOOTH_MPS
    direction = 1.0 if direction > 1.0 else (-1.0 if direction < -1.0 else direction)
    force = share_kg * ((c0 + c1 * speed) * direction + accel_mps2)
    return (force if force >= 0.0 else -force) * amps_per_n


def wheel_currents_a(
    config: RobotConfig,
    wheel_speeds_mps: Float6,
    wheel_accels_mps2: Float6,
) -> Float6:
    """Return each motor's current (A) for wheel speeds and accelerations on rough ground."""
    share, c0, c1, amps_per_n = _load_constants(config)
    v, a = wheel_speeds_mps, wheel_accels_mps2
    return (
        motor_current_a(v[0], a[0], share, c0, c1, amps_per_n),
        motor_current_a(v[1], a[1], share, c0, c1, amps_per_n),
        motor_current_a(v[2], a[2], share, c0, c1, amps_per_n),
        motor_current_a(v[3], a[3], share, c0, c1, amps_per_n),
        motor_current_a(v[4], a[4], share, c0, c1, amps_per_n),
        motor_current_a(v[5], a[5], share, c0, c1, amps_per_n),
    )


def _load_constants(config: RobotConfig) -> tuple[float, float, float, float]:
    """Return (mass share per wheel kg, rolling c0 N/kg, rough drag c1 N s/(kg m), A per N)."""
    t = config.thermal
    amps_per_n = (config.wheel_diameter_m / 2.0) / (
        t.gear_ratio * t.gear_efficiency * t.torque_constant_nmpa
    )
    return (
        config.mass_kg / 6.0,
        t.rolling_resistance * GRAVITY_MPS2,
        t.rough_drag_per_mps * GRAVITY_MPS2,
        amps_per_n,
    )


class DriverThermal:
    """Temperatures of the six motor drivers and the derating they impose.

    Heat goes in at the control rate and the temperatures move when asked:
    :meth:`load` adds one control step's ``I^2 dt`` per motor (acceleration from the change of
    wheel speed since the previous load), :meth:`advance` integrates what was loaded since its
    last call with the mean dissipation over that span, exactly for a first-order mass. The
    energy put in is therefore the same whether :meth:`advance` runs every step or every 0.2 s;
    only the timing of the heat within one span is averaged (an error of order span / (R C),
    1e-4 at 0.2 s). :meth:`step` is both at once.

    Attributes
    ----------
    temps_c : list of 6 floats
        Driver temperatures, deg C (paper wheel numbering).
    currents_a : tuple of 6 floats
        Motor currents of the last loaded step, A.
    levels : list of 6 ints
        0 = full power, 1..len(derate_steps) = derating step, len+1 = shut down.

    What :meth:`load` keeps every control step (currents, heat, last speeds) is held in tuples
    of six floats: compiled, a C struct, where a list stores each float boxed.
    """

    __slots__ = (
        "_amb",
        "_consts",
        "_decay",
        "_factors",
        "_heat",
        "_hyst",
        "_idle",
        "_last_speeds",
        "_loaded_s",
        "_per_a2",
        "_rc",
        "_rth",
        "_started",
        "_thresholds",
        "currents_a",
        "levels",
        "temps_c",
    )

    def __init__(self, config: RobotConfig, temps_c: Float6 | None = None) -> None:
        t = config.thermal
        # The thermal numbers as plain floats: a pydantic model's attributes are Python lookups.
        self._amb, self._hyst, self._idle = t.ambient_c, t.hysteresis_c, t.idle_heat_w
        self._per_a2, self._rth = t.heat_per_amp2_w, t.thermal_resistance_kpw
        self._rc = t.thermal_resistance_kpw * t.heat_capacity_jpk
        self._consts = _load_constants(config)
        self._thresholds = [s[0] for s in t.derate_steps] + [t.shutdown_c]
        self._factors = [1.0] + [s[1] for s in t.derate_steps] + [0.0]
        self._decay = (-1.0, 1.0)  # (span, exp(-span / (R C))) for the last span
        self.temps_c = list(temps_c) if temps_c is not None else [t.ambient_c] * 6
        self.currents_a: Float6 = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        self.levels = [self._level(0, temp) for temp in self.temps_c]
        self._heat: Float6 = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # I^2 dt since the last advance
        self._loaded_s = 0.0
        self._last_speeds: Float6 = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # of the previous load
        self._started = False

    @property
    def derate_factor(self) -> float:
        """Return the power factor the drivers allow now: 1 full, 0 shut down."""
        return self._factors[max(self.levels)]

    def max_temp_c(self) -> float:
        """Return the hottest driver's temperature, deg C (``max(temps_c)`` without the call)."""
        temps = self.temps_c
        peak = temps[0]
        for j in range(1, len(temps)):
            if temps[j] > peak:
                peak = temps[j]
        return peak

    @property
    def shutdown(self) -> bool:
        """Return True when any driver has shut down."""
        shut = len(self._thresholds)
        # any() over a generator is a C loop compiled; max() a Python call (checked at 5 Hz).
        return any(level == shut for level in self.levels)

    def _level(self, level: int, temp_c: float) -> int:
        """Return the new level of one driver at ``temp_c``, coming from ``level``."""
        thresholds = self._thresholds
        while level < len(thresholds) and temp_c >= thresholds[level]:
            level += 1
        hysteresis = self._hyst
        while level > 0 and temp_c < thresholds[level - 1] - hysteresis:
            level -= 1
        return level

    def load(self, wheel_speeds_mps: Float6, dt_s: float) -> None:
        """Add one control step of ``dt_s`` at these wheel speeds to the heat not yet applied.

        The acceleration is the change since the previous load over ``dt_s``, so load every
        control step (the first load after construction counts no acceleration).
        """
        share, c0, c1, amps_per_n = self._consts
        started = self._started
        inv_dt = 1.0 / dt_s if started and dt_s > 0.0 else 0.0
        v0, v1, v2, v3, v4, v5 = wheel_speeds_mps
        l0, l1, l2, l3, l4, l5 = self._last_speeds
        h0, h1, h2, h3, h4, h5 = self._heat
        # One call per motor on plain floats (a loop would index the tuples, boxing them).
        i0 = motor_current_a(v0, (v0 - l0) * inv_dt if started else 0.0, share, c0, c1, amps_per_n)
        i1 = motor_current_a(v1, (v1 - l1) * inv_dt if started else 0.0, share, c0, c1, amps_per_n)
        i2 = motor_current_a(v2, (v2 - l2) * inv_dt if started else 0.0, share, c0, c1, amps_per_n)
        i3 = motor_current_a(v3, (v3 - l3) * inv_dt if started else 0.0, share, c0, c1, amps_per_n)
        i4 = motor_current_a(v4, (v4 - l4) * inv_dt if started else 0.0, share, c0, c1, amps_per_n)
        i5 = motor_current_a(v5, (v5 - l5) * inv_dt if started else 0.0, share, c0, c1, amps_per_n)
        self.currents_a = (i0, i1, i2, i3, i4, i5)
        self._heat = (
            h0 + i0 * i0 * dt_s,
            h1 + i1 * i1 * dt_s,
            h2 + i2 * i2 * dt_s,
            h3 + i3 * i3 * dt_s,
            h4 + i4 * i4 * dt_s,
            h5 + i5 * i5 * dt_s,
        )
        self._last_speeds = (v0, v1, v2, v3, v4, v5)
        self._loaded_s += dt_s
        self._started = True

    def advance(self) -> float:
        """Heat or cool every driver by what was loaded since the last call; return the factor."""
        span = self._loaded_s
        if span <= 0.0:
            return self._factors[max(self.levels)]
        if span != self._decay[0]:
            self._decay = (span, math.exp(-span / self._rc))
        decay = self._decay[1]
        per_a2_mean = self._per_a2 / span
        idle, rth, amb = self._idle, self._rth, self._amb
        temps, levels = self.temps_c, self.levels
        h0, h1, h2, h3, h4, h5 = self._heat
        heat = [h0, h1, h2, h3, h4, h5]
        thresholds = self._thresholds
        n_levels = len(thresholds)
        top = 0
        for j in range(6):
            # The mean dissipation over the span, held constant: exact for a first-order mass.
            settle = amb + (idle + per_a2_mean * heat[j]) * rth
            temp = settle + (temps[j] - settle) * decay
            temps[j] = temp
            level = levels[j]
            # Fast path: most steps stay inside the current band.
            if (level < n_levels and temp >= thresholds[level]) or (
                level > 0 and temp < thresholds[level - 1] - self._hyst
            ):
                level = self._level(level, temp)
                levels[j] = level
            if level > top:
                top = level
        self._heat = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        self._loaded_s = 0.0
        return self._factors[top]

    def step(self, wheel_speeds_mps: Float6, dt_s: float) -> float:
        """Load one step of ``dt_s`` at these wheel speeds and advance; return the factor."""
        self.load(wheel_speeds_mps, dt_s)
        return self.advance()
