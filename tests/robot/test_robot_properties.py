"""Hypothesis properties of the kinematics: round trips, limits, desaturation invariants."""

import math

from hypothesis import assume, given, settings
from hypothesis import strategies as st

from weed_core.robot import (
    RobotConfig,
    choose_angle,
    desaturate,
    forward_kinematics,
    module_targets,
    wheel_speeds,
)

CONFIG = RobotConfig()
LIM = CONFIG.module_angle_limit_rad
HYS = CONFIG.steering.flip_hysteresis_rad

speed = st.floats(-3.0, 3.0, allow_nan=False)
rate = st.floats(-6.0, 6.0, allow_nan=False)
angle = st.floats(-LIM, LIM, allow_nan=False)
angles3 = st.tuples(angle, angle, angle)
FAST = settings(max_examples=300, deadline=None)


def _outside_dead_band(vx: float, vy: float, w: float) -> None:
    # Below the 1e-9 m/s dead band a module keeps its angle and does not drive (as WPILib
    # does), so a twist whose pivot speeds all fall inside it is not reproduced by design
    # (test_a_twist_inside_the_dead_band_comes_back_as_rest).
    assume(math.hypot(vx, vy) + abs(w) * CONFIG.pivot_radius_m > 1e-8)


def test_a_twist_inside_the_dead_band_comes_back_as_rest() -> None:
    # Hypothesis found w = 1e-9 rad/s: each pivot moves at 2.3e-10 m/s, inside the dead band
    t = module_targets(CONFIG, 0.0, 0.0, 1e-9)
    fk = forward_kinematics(CONFIG, wheel_speeds(CONFIG, t.speeds_mps, 1e-9), t.angles_rad)
    assert (fk.vx_mps, fk.vy_mps, fk.w_radps) == (0.0, 0.0, 0.0)


@FAST
@given(speed, speed, rate)
def test_ik_then_fk_returns_the_twist(vx: float, vy: float, w: float) -> None:
    _outside_dead_band(vx, vy, w)
    t = module_targets(CONFIG, vx, vy, w)
    wheels = wheel_speeds(CONFIG, t.speeds_mps, w)
    fk = forward_kinematics(CONFIG, wheels, t.angles_rad)
    assert abs(fk.vx_mps - vx) < 1e-9
    assert abs(fk.vy_mps - vy) < 1e-9
    assert abs(fk.w_radps - w) < 1e-9
    assert fk.slip_mps < 1e-9


@FAST
@given(speed, speed, rate, st.tuples(rate, rate, rate))
def test_ik_then_fk_with_steering_rates_returns_the_twist(
    vx: float, vy: float, w: float, steer: tuple[float, float, float]
) -> None:
    _outside_dead_band(vx, vy, w)
    t = module_targets(CONFIG, vx, vy, w)
    wheels = wheel_speeds(CONFIG, t.speeds_mps, w, steer)
    fk = forward_kinematics(CONFIG, wheels, t.angles_rad, steer)
    assert abs(fk.vx_mps - vx) < 1e-9 and abs(fk.vy_mps - vy) < 1e-9
    assert abs(fk.w_radps - w) < 1e-9 and fk.slip_mps < 1e-9


@FAST
@given(speed, speed, rate, st.one_of(st.none(), angles3))
def test_target_angles_always_within_limits(
    vx: float, vy: float, w: float, current: tuple[float, float, float] | None
) -> None:
    t = module_targets(CONFIG, vx, vy, w, current)
    assert all(abs(a) <= LIM for a in t.angles_rad)
    # The target is the pivot velocity's direction or its reverse, up to the hysteresis clamp.
    for i in range(3):
        s = t.speeds_mps[i]
        u = math.hypot(vx - w * CONFIG.module_pivots_m[i][1], vy + w * CONFIG.module_pivots_m[i][0])
        assert abs(s) <= u + 1e-12
        assert abs(s) >= u * math.cos(HYS) - 1e-9  # below 1e-9 m/s a module stands still


@FAST
@given(st.floats(-math.pi, math.pi), angle)
def test_choose_angle_never_leaves_limits_and_keeps_direction(direction: float, cur: float) -> None:
    a, flipped = choose_angle(direction, cur, LIM, HYS)
    assert -LIM <= a <= LIM
    # The axis agrees with the direction (forwards or backwards) within the hysteresis band.
    sign = -1.0 if flipped else 1.0
    dot = sign * (math.cos(a) * math.cos(direction) + math.sin(a) * math.sin(direction))
    assert dot >= math.cos(HYS) - 1e-12


@FAST
@given(st.lists(st.floats(-10.0, 10.0, allow_nan=False), min_size=6, max_size=6))
def test_desaturation_keeps_ratios_and_respects_the_limit(v: list[float]) -> None:
    wheels = (v[0], v[1], v[2], v[3], v[4], v[5])
    out, k = desaturate(wheels, CONFIG.max_wheel_speed_mps)
    assert 0.0 <= k <= 1.0
    assert max(abs(x) for x in out) <= CONFIG.max_wheel_speed_mps + 1e-12
    for a, b in zip(wheels, out, strict=True):
        assert abs(b - k * a) <= 1e-12
    if max(abs(x) for x in wheels) <= CONFIG.max_wheel_speed_mps:
        assert k == 1.0 and out == wheels


@FAST
@given(speed, speed, rate)
def test_desaturated_twist_is_the_command_scaled(vx: float, vy: float, w: float) -> None:
    _outside_dead_band(vx, vy, w)
    t = module_targets(CONFIG, vx, vy, w)
    out, k = desaturate(wheel_speeds(CONFIG, t.speeds_mps, w), CONFIG.max_wheel_speed_mps)
    fk = forward_kinematics(CONFIG, out, t.angles_rad)
    assert abs(fk.vx_mps - k * vx) < 1e-9
    assert abs(fk.vy_mps - k * vy) < 1e-9
    assert abs(fk.w_radps - k * w) < 1e-9
