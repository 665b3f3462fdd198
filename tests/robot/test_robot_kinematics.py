"""Inverse and forward kinematics, scenario by scenario (WPILib style), plus the flip rule."""

import math

import pytest

from weed_core.robot import (
    RobotConfig,
    choose_angle,
    desaturate,
    forward_kinematics,
    geometry_of,
    icr_of_twist,
    module_targets,
    wheel_speeds,
)

CONFIG = RobotConfig()
G = geometry_of(CONFIG)
R = CONFIG.pivot_radius_m
H = CONFIG.module_track_m / 2
TOL = 1e-12


def ik(vx: float, vy: float, w: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
    t = module_targets(CONFIG, vx, vy, w)
    return t.angles_rad, wheel_speeds(CONFIG, t.speeds_mps, w)


def test_inverse_kinematics_rotate_in_place() -> None:
    angles, wheels = ik(0.0, 0.0, 1.0)
    # Every pivot moves tangentially: perpendicular to its radius, so module 1 (on +x) points
    # along +y (90 deg); module 2 (at +120 deg) moves along 210 deg, driven flipped at 30 deg;
    # module 3 (at -120 deg) moves along -30 deg.
    assert angles == pytest.approx((math.pi / 2, math.pi / 6, -math.pi / 6), abs=TOL)
    t = module_targets(CONFIG, 0.0, 0.0, 1.0)
    assert t.flipped == (False, True, False)
    assert t.speeds_mps == pytest.approx((R, -R, R), abs=TOL)
    for i in range(3):
        s = t.speeds_mps[i]
        assert abs(s) == pytest.approx(R * 1.0, abs=TOL)
        # The module turns with the body at w: v_L,R = s -/+ (D/2) w.
        assert wheels[2 * i] == pytest.approx(s - H, abs=TOL)
        assert wheels[2 * i + 1] == pytest.approx(s + H, abs=TOL)


@pytest.mark.parametrize(
    ("vx", "vy", "angle", "speed"),
    [
        (1.0, 0.0, 0.0, 1.0),  # +x: straight ahead
        (-1.0, 0.0, 0.0, -1.0),  # -x: wheels reverse rather than the modules turning 180 deg
        (0.0, 1.0, math.pi / 2, 1.0),  # +y: strafe left
        (0.0, -1.0, -math.pi / 2, 1.0),  # -y: strafe right
        (1.0, 1.0, math.pi / 4, math.sqrt(2.0)),  # diagonal
        (-1.0, 1.0, -math.pi / 4, -math.sqrt(2.0)),  # back-left diagonal: flipped
    ],
)
def test_inverse_kinematics_pure_translation(
    vx: float, vy: float, angle: float, speed: float
) -> None:
    angles, wheels = ik(vx, vy, 0.0)
    assert angles == pytest.approx((angle,) * 3, abs=TOL)
    assert wheels == pytest.approx((speed,) * 6, abs=TOL)


def test_inverse_kinematics_translation_while_rotating() -> None:
    vx, vy, w = 0.5, 0.2, 0.8
    t = module_targets(CONFIG, vx, vy, w)
    wheels = wheel_speeds(CONFIG, t.speeds_mps, w)
    for i in range(3):
        ux = vx - w * G.pivots_y_m[i]
        uy = vy + w * G.pivots_x_m[i]
        a, s = t.angles_rad[i], t.speeds_mps[i]
        # The module's velocity vector is the pivot's velocity.
        assert (s * math.cos(a), s * math.sin(a)) == pytest.approx((ux, uy), abs=TOL)
        assert (wheels[2 * i] + wheels[2 * i + 1]) / 2 == pytest.approx(s, abs=TOL)
        assert (wheels[2 * i + 1] - wheels[2 * i]) / (2 * H) == pytest.approx(w, abs=TOL)
    fk = forward_kinematics(CONFIG, wheels, t.angles_rad)
    assert (fk.vx_mps, fk.vy_mps, fk.w_radps) == pytest.approx((vx, vy, w), abs=TOL)
    assert fk.slip_mps == pytest.approx(0.0, abs=1e-12)
    icr = icr_of_twist(vx, vy, w)
    assert icr == pytest.approx((-vy / w, vx / w))


def test_command_beyond_wheel_limits_is_desaturated_keeping_icr_and_ratios() -> None:
    vx, vy, w = 3.0, 2.0, 4.0  # far beyond 2.9 m/s wheels
    t = module_targets(CONFIG, vx, vy, w)
    raw = wheel_speeds(CONFIG, t.speeds_mps, w)
    scaled, k = desaturate(raw, CONFIG.max_wheel_speed_mps)
    assert 0 < k < 1
    assert max(abs(v) for v in scaled) == pytest.approx(CONFIG.max_wheel_speed_mps, abs=1e-12)
    for a, b in zip(raw, scaled, strict=True):
        assert b == pytest.approx(k * a, abs=1e-12)
    fk = forward_kinematics(CONFIG, scaled, t.angles_rad)
    assert (fk.vx_mps, fk.vy_mps, fk.w_radps) == pytest.approx((k * vx, k * vy, k * w), abs=1e-12)
    assert icr_of_twist(fk.vx_mps, fk.vy_mps, fk.w_radps) == pytest.approx(icr_of_twist(vx, vy, w))


def test_desaturate_leaves_feasible_speeds_alone() -> None:
    v = (0.1, -0.2, 2.9, -2.9, 0.0, 1.0)
    assert desaturate(v, 2.9) == (v, 1.0)
    assert desaturate(v, 0.0) == ((0.0,) * 6, 0.0)


def test_zero_twist_keeps_current_module_angles() -> None:
    t = module_targets(CONFIG, 0.0, 0.0, 0.0, (0.3, -0.2, 1.0))
    assert t.angles_rad == (0.3, -0.2, 1.0) and t.speeds_mps == (0.0, 0.0, 0.0)


LIM = math.pi / 2
HYS = CONFIG.steering.flip_hysteresis_rad


def test_flip_beyond_limit_plus_hysteresis_reverses_the_module() -> None:
    # From +90 deg, a target 5 deg past the limit holds the module at the stop, not flipped.
    angle, flipped = choose_angle(math.radians(95), LIM, LIM, HYS)
    assert (angle, flipped) == (LIM, False)
    # Past the hysteresis band it flips to the other representation.
    angle, flipped = choose_angle(math.radians(95) + HYS, LIM, LIM, HYS)
    assert flipped and angle == pytest.approx(math.radians(95) + HYS - math.pi)


def test_command_oscillating_across_90_deg_does_not_swing_the_module() -> None:
    current = math.radians(88)
    chosen = []
    for k in range(40):
        direction = math.radians(90 + 6 * math.sin(k))  # 84..96 deg, across the limit
        angle, flipped = choose_angle(direction, current, LIM, HYS)
        chosen.append((angle, flipped))
        current = angle  # the module reaches its target each step
    assert all(not f for _, f in chosen)
    assert all(math.radians(83) < a <= LIM for a, _ in chosen)
    # And from the flipped side it stays flipped: the same physical state, no sweep.
    current = -math.radians(88)
    for k in range(40):
        direction = math.radians(90 + 6 * math.sin(k))
        angle, flipped = choose_angle(direction, current, LIM, HYS)
        assert flipped and -LIM <= angle < -math.radians(83)
        current = angle


def test_forward_kinematics_reports_slip_when_wheels_disagree() -> None:
    t = module_targets(CONFIG, 1.0, 0.0, 0.0)
    wheels = list(wheel_speeds(CONFIG, t.speeds_mps, 0.0))
    wheels[0] += 0.3
    wheels[1] += 0.3  # module 1 rolls faster than the others: no rigid motion fits
    fk = forward_kinematics(CONFIG, tuple(wheels), t.angles_rad)  # type: ignore[arg-type]
    assert fk.slip_mps > 0.05
    assert fk.vx_mps == pytest.approx(1.1, abs=1e-12)  # least squares splits the difference


def test_forward_kinematics_with_steer_rates_uses_the_yaw_rows() -> None:
    vx, vy, w = 0.4, -0.3, 0.5
    rates = (0.2, -0.1, 0.3)
    t = module_targets(CONFIG, vx, vy, w)
    wheels = wheel_speeds(CONFIG, t.speeds_mps, w, rates)
    fk = forward_kinematics(CONFIG, wheels, t.angles_rad, rates)
    assert (fk.vx_mps, fk.vy_mps, fk.w_radps) == pytest.approx((vx, vy, w), abs=1e-12)
    assert fk.slip_mps == pytest.approx(0.0, abs=1e-12)
    wrong = forward_kinematics(CONFIG, wheels, t.angles_rad, (0.0, 0.0, 0.0))
    assert wrong.slip_mps > 1e-3  # the wheels' yaw rates disagree with zero steering


def test_world_velocity_rotates_into_the_body_frame() -> None:
    from weed_core.robot import body_from_world

    # Body facing north (yaw 90 deg): a velocity to the north is straight ahead, east is right.
    assert body_from_world(0.0, 1.0, math.pi / 2) == pytest.approx((1.0, 0.0), abs=TOL)
    assert body_from_world(1.0, 0.0, math.pi / 2) == pytest.approx((0.0, -1.0), abs=TOL)
