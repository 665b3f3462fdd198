"""The hot path's unrolled twins agree with the readable kinematics they stand in for.

``robot/drive.py``'s ``_module`` is ``kinematics.module_targets`` for one module, unrolled for
the control step; ``DriverThermal.load`` computes the currents ``wheel_currents_a`` states.
"""

from __future__ import annotations

import math

from hypothesis import assume, given, settings
from hypothesis import strategies as st

from weed_core.robot import DriverThermal, RobotConfig, module_targets, wheel_currents_a
from weed_core.robot.drive import _module
from weed_core.robot.kinematics import Float3, Float6, geometry_of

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
def test_unrolled_module_targets_match_the_kinematics_bit_for_bit(
    vx: float, vy: float, w: float, measured: Float3
) -> None:
    px, py = GEOM.pivots_x_m, GEOM.pivots_y_m
    lim, flip_lim = LIM, LIM + GEOM.flip_hysteresis_rad
    ref = module_targets(CONFIG, vx, vy, w, measured)
    for i in range(3):
        ux, uy = vx - w * py[i], vy + w * px[i]
        # The two differ only in how they call a pivot at rest (|ux|+|uy| vs hypot below 1e-9).
        assume(math.hypot(ux, uy) > 1e-8)
        a, flipped, _, target_speed = _module(ux, uy, measured[i], lim, flip_lim)
        assert a == ref.angles_rad[i]
        assert flipped == ref.flipped[i]
        # Unclamped, the twin takes the pivot speed's magnitude where the kinematics project
        # it on the target axis: the same number up to rounding.
        assert math.isclose(target_speed, ref.speeds_mps[i], rel_tol=1e-12, abs_tol=1e-12)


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
