"""The control step's per-module helpers agree bit for bit with the kinematics they restate.

``DriveController.step`` calls ``kinematics.module_command`` once per module (it replaced an
unrolled twin, ``drive._module``, once measured to cost nothing compiled: bench/bench_twins.py);
``module_command`` must give ``module_targets``' angle, flip and speed exactly, and the drive
speed along the measured axis. ``DriverThermal.load`` computes the currents
``wheel_currents_a`` states.
"""

from __future__ import annotations

import math

from hypothesis import given, settings
from hypothesis import strategies as st

from weed_core.robot import DriverThermal, RobotConfig, module_targets, wheel_currents_a
from weed_core.robot.drive import DriveController, _lead
from weed_core.robot.kinematics import (
    Float3,
    Float6,
    fit_rolling_only,
    forward_kinematics,
    geometry_of,
    module_command,
)

CONFIG = RobotConfig()
GEOM = geometry_of(CONFIG)
LIM = GEOM.angle_limit_rad
speed = st.floats(-3.0, 3.0, allow_nan=False)
rate = st.floats(-6.0, 6.0, allow_nan=False)
angle = st.floats(-LIM, LIM, allow_nan=False)
wheel = st.floats(-2.9, 2.9, allow_nan=False)
FAST = settings(max_examples=200, deadline=None)


@FAST
@given(speed, speed, rate, st.tuples(angle, angle, angle))
def test_module_command_is_module_targets_per_module_bit_for_bit(
    vx: float, vy: float, w: float, measured: Float3
) -> None:
    px, py = GEOM.pivots_x_m, GEOM.pivots_y_m
    ref = module_targets(CONFIG, vx, vy, w, measured)
    for i in range(3):
        ux, uy = vx - w * py[i], vy + w * px[i]
        a, flipped, drive, target_speed = module_command(
            ux, uy, measured[i], LIM, GEOM.flip_hysteresis_rad
        )
        assert (a, flipped, target_speed) == (
            ref.angles_rad[i],
            ref.flipped[i],
            ref.speeds_mps[i],
        )
        moving = math.hypot(ux, uy) >= 1e-9
        phi = measured[i]
        assert drive == (ux * math.cos(phi) + uy * math.sin(phi) if moving else 0.0)


@FAST
@given(speed, speed, rate, st.tuples(angle, angle, angle))
def test_the_control_steps_targets_are_the_kinematics_targets(
    vx: float, vy: float, w: float, measured: Float3
) -> None:
    ref = module_targets(CONFIG, vx, vy, w, measured)
    out = DriveController(CONFIG).step(vx, vy, w, measured, CONFIG.dt_s)
    assert out.target_angles_rad == ref.angles_rad
    assert out.target_speeds_mps == ref.speeds_mps
    assert out.flipped == ref.flipped


@FAST
@given(st.tuples(*[wheel] * 6), st.tuples(*[wheel] * 6))
def test_the_thermal_models_currents_are_the_calibrated_formula(
    before: Float6, after: Float6
) -> None:
    dt = CONFIG.dt_s
    inv_dt = 1.0 / dt  # as the model differences them
    th = DriverThermal(CONFIG)
    th.load(before, dt)
    th.load(after, dt)
    accels: Float6 = (
        (after[0] - before[0]) * inv_dt,
        (after[1] - before[1]) * inv_dt,
        (after[2] - before[2]) * inv_dt,
        (after[3] - before[3]) * inv_dt,
        (after[4] - before[4]) * inv_dt,
        (after[5] - before[5]) * inv_dt,
    )
    assert tuple(th.currents_a) == wheel_currents_a(CONFIG, after, accels)


@FAST
@given(st.tuples(*[wheel] * 6), st.tuples(angle, angle, angle))
def test_the_unrolled_rolling_fit_is_the_general_fit_bit_for_bit(
    wheels: Float6, angles: Float3
) -> None:
    # fit_rolling_only stays unrolled (the plant calls it every step): it must be
    # forward_kinematics without yaw-rate rows, to the last bit.
    general = forward_kinematics(GEOM, wheels, angles, yaw_rows=(False, False, False))
    assert fit_rolling_only(GEOM, wheels, angles) == general


@FAST
@given(st.tuples(*[wheel] * 6), st.tuples(*[wheel] * 6), st.floats(0.0, 0.5), st.floats(0.1, 3.0))
def test_the_lead_of_each_wheel_is_capped_then_limited(
    wanted: Float6, last: Float6, cap: float, limit: float
) -> None:
    gain = 6.0
    led = _lead(wanted, last, gain, cap, limit)
    for w, p, out in zip(wanted, last, led, strict=True):
        assert out == min(limit, max(-limit, w + min(cap, max(-cap, gain * (w - p)))))
