"""Motor-driver heating and graded derating (paper, section 6, lesson ii)."""

import math
from typing import cast

import pytest

from weed_core.robot import DriverThermal, Robot, RobotConfig, wheel_currents_a
from weed_core.robot.kinematics import Float6

CONFIG = RobotConfig()
TH = CONFIG.thermal
STEPS = TH.derate_steps  # ((70, 0.8), (80, 0.6), (90, 0.4), (100, 0.2))


def at(temp_c: float) -> DriverThermal:
    return DriverThermal(CONFIG, temps_c=(TH.ambient_c,) * 5 + (temp_c,))


def test_derating_factor_steps_down_at_each_threshold() -> None:
    assert at(TH.ambient_c).derate_factor == 1.0
    previous = 1.0
    for temp, factor in STEPS:
        assert at(temp - 0.01).derate_factor == previous
        assert at(temp).derate_factor == factor
        previous = factor
    # The hottest driver decides for the robot.
    assert at(STEPS[1][0] + 1).derate_factor == STEPS[1][1]


def test_shutdown_at_and_above_shutdown_temperature() -> None:
    below = at(TH.shutdown_c - 0.01)
    assert not below.shutdown and below.derate_factor == STEPS[-1][1]
    hot = at(TH.shutdown_c)
    assert hot.shutdown and hot.derate_factor == 0.0


def test_cooling_restores_power_step_by_step_with_hysteresis() -> None:
    th = at(TH.shutdown_c + 1.0)
    assert th.shutdown
    factors = []
    for _ in range(3000):  # standing still, five-second steps: cools towards ambient
        th.step((0.0,) * 6, 5.0)
        factors.append(th.derate_factor)
        if th.levels[5] == 1:
            # Still derated just below the first threshold: the step clears 3 K lower.
            assert th.temps_c[5] >= STEPS[0][0] - TH.hysteresis_c
    idle_c = TH.ambient_c + TH.idle_heat_w * TH.thermal_resistance_kpw
    assert th.temps_c[5] == pytest.approx(idle_c, abs=0.01)
    distinct = [f for i, f in enumerate(factors) if i == 0 or f != factors[i - 1]]
    assert distinct == [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]


def test_factor_does_not_chatter_at_a_threshold() -> None:
    th = at(STEPS[0][0])  # exactly at 70 C: derated
    for k in range(200):
        # Heating just enough to dither the temperature around the threshold.
        th.temps_c[5] = STEPS[0][0] + (0.5 if k % 2 else -0.5)
        th.step((0.0,) * 6, 1e-3)
        assert th.derate_factor == STEPS[0][1]


def test_current_comes_from_rolling_resistance_and_acceleration() -> None:
    cruise = wheel_currents_a(CONFIG, (2.0,) * 6, (0.0,) * 6)
    slow = wheel_currents_a(CONFIG, (0.8,) * 6, (0.0,) * 6)
    accel = wheel_currents_a(CONFIG, (0.8,) * 6, (1.0,) * 6)
    assert cruise[0] == pytest.approx(2.64, abs=0.01)  # the documented operating point
    assert slow[0] == pytest.approx(1.42, abs=0.01)
    assert accel[0] > slow[0]
    assert wheel_currents_a(CONFIG, (0.0,) * 6, (0.0,) * 6) == (0.0,) * 6


def test_sustained_maximum_speed_reaches_first_derate_in_10_to_20_minutes() -> None:
    robot = Robot(CONFIG)
    dt = CONFIG.dt_s
    t = 0.0
    first_derate_s = None
    while t < 25 * 60:
        robot.step(CONFIG.maximum_speed_mps, 0.0, 0.0, dt)
        t += dt
        if robot.thermal.derate_factor < 1.0:
            first_derate_s = t
            break
    assert first_derate_s is not None
    assert 10 * 60 <= first_derate_s <= 20 * 60
    assert robot.thermal.derate_factor == STEPS[0][1]


def test_conservative_speed_never_derates_within_an_hour() -> None:
    th = DriverThermal(CONFIG)
    peak = 0.0
    for _ in range(3600):
        th.step((CONFIG.conservative_speed_mps,) * 6, 1.0)
        peak = max(peak, *th.temps_c)
        assert th.derate_factor == 1.0
    assert peak < STEPS[0][0] - 10.0  # a clear margin, not a near miss


def _wobble_mps(t_s: float) -> float:
    """Return a wheel speed with the quick ripple of closed-loop control on top of a cruise."""
    return 1.5 + 0.15 * math.sin(math.tau * t_s / 0.7) + 0.05 * math.sin(math.tau * t_s / 0.23)


def _exact(dt_s: float, advance_every: int, duration_s: float = 600.0) -> list[float]:
    """Return the temperatures after loading every ``dt_s`` and advancing every few loads."""
    th = DriverThermal(CONFIG)
    n = round(duration_s / dt_s)
    for i in range(n):
        v = _wobble_mps(i * dt_s)
        th.load((v, v, v, v, v, v), dt_s)
        if (i + 1) % advance_every == 0:
            th.advance()
    th.advance()
    return th.temps_c


def _sampled(period_s: float, duration_s: float = 600.0) -> list[float]:
    """Return the temperatures of the old scheme: one step per period, speeds of that instant."""
    th = DriverThermal(CONFIG)
    for i in range(round(duration_s / period_s)):
        v = _wobble_mps(i * period_s)
        th.step((v, v, v, v, v, v), period_s)
    return th.temps_c


def test_the_simulator_and_the_calibration_share_one_current_formula() -> None:
    th = DriverThermal(CONFIG)
    dt = CONFIG.dt_s
    before: Float6 = (0.0, 0.5, 1.0, -1.0, 2.0, -2.0)
    after: Float6 = (0.01, 0.52, 0.98, -1.03, 2.0, -1.99)
    th.load(before, dt)
    th.load(after, dt)
    accels = cast(Float6, tuple((a - b) * (1.0 / dt) for a, b in zip(after, before, strict=True)))
    assert tuple(th.currents_a) == wheel_currents_a(CONFIG, after, accels)


def test_exact_heating_does_not_depend_on_how_often_temperatures_advance() -> None:
    every_step = _exact(0.02, 1)
    for every in (10, 50, 250):  # 0.2 s (the simulator), 1 s, 5 s
        for a, b in zip(_exact(0.02, every), every_step, strict=True):
            assert a == pytest.approx(b, abs=0.02)
    assert every_step[0] > TH.ambient_c + 10.0  # it did heat: the comparison means something


def test_exact_heating_converges_with_the_control_step() -> None:
    fine = _exact(0.005, 40)[0]
    assert _exact(0.01, 20)[0] == pytest.approx(fine, abs=0.05)
    assert _exact(0.02, 10)[0] == pytest.approx(fine, abs=0.2)


def test_old_sampled_stepping_misses_acceleration_heat_and_agrees_as_its_step_shrinks() -> None:
    exact = _exact(0.005, 40)[0]
    errors = [abs(_sampled(p)[0] - exact) for p in (0.2, 0.1, 0.02, 0.005)]
    assert errors[0] > 0.5  # at 5 Hz the ripple's acceleration current is averaged away
    assert errors == sorted(errors, reverse=True)
    assert errors[-1] < 0.05  # at the same step both are the same formulation
