"""Motor-driver heating and graded derating (paper, section 6, lesson ii)."""

import pytest

from weed_core.robot import DriverThermal, Robot, RobotConfig, wheel_currents_a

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
