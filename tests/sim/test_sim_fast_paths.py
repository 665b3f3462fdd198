"""The simulator's fast paths (issue 11) agree bit for bit with the readable forms they replace.

The loop steps the robot with ``Robot.act`` (``Robot.step`` without building its result), the
leg clamps its speed without ``math.hypot`` when far from the limit, the drivers' heat is loaded
from tuples instead of lists, and the sonar skips a clearance test it has already made. Each is
compared here with the form it stands for, over random inputs and at the edges where the two
could part (a speed one ulp either side of the limit).
"""

from __future__ import annotations

import math

from hypothesis import given, settings
from hypothesis import strategies as st

from weed_core.nav.leg import limit_speed
from weed_core.nav.progress import DisplacementProgressChecker
from weed_core.robot import DriverThermal, Robot, RobotConfig
from weed_core.robot.thermal import _load_constants, motor_current_a
from weed_core.world.raycast import EdgeCache, cast_rays

FAST = settings(max_examples=300, deadline=None)
CONFIG = RobotConfig()
speed = st.floats(-5.0, 5.0, allow_nan=False)


def hypot_limit(vx: float, vy: float, vmax: float) -> tuple[float, float]:
    """The leg's speed clamp as it was written before: hypot every step."""
    v = math.hypot(vx, vy)
    if v > vmax > 0.0:
        return vx * vmax / v, vy * vmax / v
    return vx, vy


@FAST
@given(speed, speed, st.floats(0.0, 4.0, allow_nan=False))
def test_the_speed_clamp_without_hypot_is_the_hypot_clamp(
    vx: float, vy: float, vmax: float
) -> None:
    assert limit_speed(vx, vy, vmax) == hypot_limit(vx, vy, vmax)


@FAST
@given(st.floats(0.01, 3.0), st.floats(-math.pi, math.pi), st.integers(-3, 3))
def test_the_speed_clamp_agrees_within_ulps_of_the_limit(
    vmax: float, heading: float, ulps: int
) -> None:
    # A speed of vmax moved by a few ulps, in any direction: where a shortcut would go wrong.
    v = vmax
    for _ in range(abs(ulps)):
        v = math.nextafter(v, math.inf if ulps > 0 else 0.0)
    vx, vy = v * math.cos(heading), v * math.sin(heading)
    assert limit_speed(vx, vy, vmax) == hypot_limit(vx, vy, vmax)


def test_the_speed_clamp_keeps_tiny_and_zero_limits() -> None:
    cases = [(1e-160, 1e-160, 1e-160), (3.0, 4.0, 0.0), (0.0, 0.0, 1.0), (3.0, 4.0, 5.0)]
    for vx, vy, vmax in cases:
        assert limit_speed(vx, vy, vmax) == hypot_limit(vx, vy, vmax)
    assert limit_speed(3.0, 4.0, 2.5) == (1.5, 2.0)


def random_commands(n: int, seed: int) -> list[tuple[float, float, float, tuple[float, ...]]]:
    """Return n body twists with potentiometer readings, from a seeded generator."""
    import random

    rng = random.Random(seed)
    return [
        (
            rng.uniform(-2.0, 2.0),
            rng.uniform(-2.0, 2.0),
            rng.uniform(-2.0, 2.0),
            tuple(rng.uniform(-1.5, 1.5) for _ in range(3)),
        )
        for _ in range(n)
    ]


def test_robot_act_moves_the_robot_exactly_as_step_without_heat() -> None:
    a, b = Robot(CONFIG), Robot(CONFIG)
    b.plant.set_brake(1, True)  # one module braked in both for part of the run
    a.plant.set_brake(1, True)
    for i, (vx, vy, w, pots) in enumerate(random_commands(400, 7)):
        if i == 200:
            a.plant.set_brake(1, False)
            b.plant.set_brake(1, False)
        twist = a.step(vx, vy, w, CONFIG.dt_s, 0.8, pots, thermal=False)
        b.act(vx, vy, w, CONFIG.dt_s, 0.8, (pots[0], pots[1], pots[2]))
        pa, pb = a.plant, b.plant
        assert (pa.x_m, pa.y_m, pa.yaw_rad) == (pb.x_m, pb.y_m, pb.yaw_rad)
        assert pa.module_angles_rad == pb.module_angles_rad
        assert pa.wheel_speeds_mps == pb.wheel_speeds_mps
        assert pa.steer_rates_radps == pb.steer_rates_radps
        assert twist == pb.twist == (pb.vx_mps, pb.vy_mps, pb.w_radps, pb.slip_mps)
        assert a.last_output == b.last_output
    assert b.last_output is not None and len(b.last_output.wheel_commands_mps) == 6


def test_a_new_robot_has_no_last_output_and_a_zero_twist() -> None:
    r = Robot(CONFIG)
    assert r.last_output is None
    assert tuple(r.plant.twist) == (0.0, 0.0, 0.0, 0.0)


def list_load_heat(speeds: list[tuple[float, ...]], dt: float) -> list[float]:
    """The drivers' heat as the list loop computed it before the tuples (one span)."""
    share, c0, c1, amps_per_n = _load_constants(CONFIG)
    heat, last = [0.0] * 6, [0.0] * 6
    for n, v in enumerate(speeds):
        inv_dt = 1.0 / dt if n > 0 else 0.0
        for j in range(6):
            accel = (v[j] - last[j]) * inv_dt if n > 0 else 0.0
            amps = motor_current_a(v[j], accel, share, c0, c1, amps_per_n)
            heat[j] += amps * amps * dt
            last[j] = v[j]
    return heat


def test_the_drivers_heat_from_tuples_is_the_list_loops_heat() -> None:
    import random

    rng = random.Random(3)
    speeds = [tuple(rng.uniform(-2.9, 2.9) for _ in range(6)) for _ in range(10)]
    th = DriverThermal(CONFIG)
    for v in speeds:
        th.load((v[0], v[1], v[2], v[3], v[4], v[5]), CONFIG.dt_s)
    heat = list_load_heat(speeds, CONFIG.dt_s)
    # advance() turns the heat into temperatures; the same heat gives the same bits.
    t = CONFIG.thermal
    span = 10 * CONFIG.dt_s
    decay = math.exp(-span / (t.thermal_resistance_kpw * t.heat_capacity_jpk))
    per = t.heat_per_amp2_w / span
    want = []
    for j in range(6):
        settle = t.ambient_c + (t.idle_heat_w + per * heat[j]) * t.thermal_resistance_kpw
        want.append(settle + (t.ambient_c - settle) * decay)
    th.advance()
    assert th.temps_c == want


def test_the_progress_checker_keeps_its_baseline_semantics() -> None:
    c = DisplacementProgressChecker(1.0, 5.0)
    assert c.baseline_t_s is None
    assert c.check(0.0, 0.0, 0.0) and c.baseline_t_s == 0.0
    assert c.check(0.5, 0.5, 4.0)  # inside the radius, within the allowance
    assert not c.check(0.5, 0.5, 5.5)  # inside the radius, allowance spent
    assert c.check(2.0, 0.0, 6.0) and c.baseline_t_s == 6.0  # moved: new baseline
    c.reset()
    assert c.baseline_t_s is None and c.check(9.0, 9.0, 100.0)


def test_a_bound_checked_fan_casts_as_the_unchecked_one() -> None:
    import numpy as np

    x1 = np.array([3.0, -4.0, 0.0])
    y1 = np.array([-1.0, 2.0, 5.0])
    x2 = np.array([3.0, -4.0, 2.0])
    y2 = np.array([1.0, 4.0, 5.0])
    cache = EdgeCache(x1, y1, x2, y2, 20.0, 2.0)
    cache.update(0.0, 0.0)
    for k in range(36):
        a = k * math.tau / 36
        fan = [a - 0.2, a, a + 0.2]
        cos_d, sin_d = [math.cos(b) for b in fan], [math.sin(b) for b in fan]
        free = cast_rays(cache, 0.1, 0.2, cos_d, sin_d, 6.0)
        assert cast_rays(cache, 0.1, 0.2, cos_d, sin_d, 6.0, bound_checked=True) == free


@FAST
@given(st.floats(allow_nan=False, allow_infinity=False, min_value=-1e150, max_value=1e150))
def test_math_pow_two_is_the_power_operator_not_a_product(a: float) -> None:
    # The edge distance squares with math.pow(a, 2.0) (a C call compiled) for a ** 2; the
    # bits must be the operator's, sign of zero included.
    assert math.pow(a, 2.0) == a**2
    assert math.copysign(1.0, math.pow(a, 2.0)) == math.copysign(1.0, a**2)


def test_the_hottest_driver_is_max_of_the_temperatures() -> None:
    th = DriverThermal(CONFIG, temps_c=(20.0, 61.5, 33.0, 61.5, -4.0, 12.0))
    assert th.max_temp_c() == max(th.temps_c) == 61.5
    th.temps_c[4] = 99.0
    assert th.max_temp_c() == 99.0
