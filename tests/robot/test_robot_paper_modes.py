"""The paper's section 4 modes fall out of the general form, checked equation by equation.

The paper counts clockwise positive (Z down); here omega and R are CCW/left-positive. Where an
equation is quoted, its ENU form is written next to it.
"""

import math

import pytest

from weed_core.robot import (
    RobotConfig,
    constant_orientation_mode,
    forward_kinematics,
    geometry_of,
    rotating_body_mode,
    straight_mode,
    twist_from_icr,
)

CONFIG = RobotConfig()
G = geometry_of(CONFIG)
D = CONFIG.module_track_m
TOL = 1e-12


@pytest.mark.parametrize("direction_deg", [0.0, 30.0, -60.0, 90.0, 150.0])
def test_eq5_to_7_straight_all_six_wheels_equal_and_v_is_their_mean(direction_deg: float) -> None:
    V = 0.8
    m = straight_mode(CONFIG, V, math.radians(direction_deg))
    v1, v2, v3, v4, v5, v6 = m.wheel_speeds_mps
    # (5) v1 = v2 = ... = v6 (all +V, or all -V when the modules drive flipped)
    assert len({round(v, 12) for v in m.wheel_speeds_mps}) == 1
    assert abs(v1) == pytest.approx(V, abs=TOL)
    # (6) V_mod1 = (v1+v2)/2 = V_mod2 = (v3+v4)/2 = V_mod3 = (v5+v6)/2
    vmod = ((v1 + v2) / 2, (v3 + v4) / 2, (v5 + v6) / 2)
    assert vmod == pytest.approx(m.module_speeds_mps, abs=TOL)
    assert vmod[0] == pytest.approx(vmod[1], abs=TOL) == pytest.approx(vmod[2], abs=TOL)
    # (7) V = (V_mod1 + V_mod2 + V_mod3)/3 = (v1 + ... + v6)/6, along every module's angle
    assert abs(sum(vmod) / 3) == pytest.approx(V, abs=TOL)
    assert abs(sum(m.wheel_speeds_mps) / 6) == pytest.approx(V, abs=TOL)
    assert len({round(a, 12) for a in m.module_angles_rad}) == 1  # same angle for all
    fk = forward_kinematics(CONFIG, m.wheel_speeds_mps, m.module_angles_rad)
    assert math.hypot(fk.vx_mps, fk.vy_mps) == pytest.approx(V, abs=TOL)
    assert fk.w_radps == pytest.approx(0.0, abs=TOL)


def test_speed_scaling_factor_k_limits_the_robot_speed() -> None:
    # V_i,max = k v_i,max: with k = 0.5 the straight speed tops out at half the wheel limit.
    from weed_core.robot import DriveController

    c = DriveController(CONFIG)
    out = c.step(5.0, 0.0, 0.0, (0.0, 0.0, 0.0), CONFIG.dt_s, speed_limit_factor=0.5)
    assert out.wheel_commands_mps == pytest.approx((0.5 * CONFIG.max_wheel_speed_mps,) * 6)


@pytest.mark.parametrize(("V", "R"), [(0.5, 2.0), (1.0, -3.0), (0.3, 0.5)])
def test_eq8_to_10_constant_body_orientation(V: float, R: float) -> None:
    m = constant_orientation_mode(CONFIG, V, R, direction_rad=math.radians(20))
    omega = V / R  # (10) V_mod = R * omega_mod, the same omega for every module
    assert m.twist[2] == 0.0  # the body does not rotate
    assert m.steer_rates_radps == pytest.approx((omega,) * 3, abs=TOL)
    for i in range(3):
        vL, vR = m.wheel_speeds_mps[2 * i], m.wheel_speeds_mps[2 * i + 1]
        # (8) paper: vL = w(R + D/2), vR = w(R - D/2) clockwise; ENU: vL = w(R - D/2),
        # vR = w(R + D/2) (both omega and R change sign, the products do not).
        assert vL == pytest.approx(omega * (R - D / 2), abs=TOL)
        assert vR == pytest.approx(omega * (R + D / 2), abs=TOL)
        # (9) v_{2i-1} + v_{2i} = 2V
        assert vL + vR == pytest.approx(2 * V, abs=TOL)
        # (1) omega_mod = (vR - vL)/D in ENU
        assert (vR - vL) / D == pytest.approx(omega, abs=TOL)
    # Every module has the same angle and speed: the body translates along the arc.
    assert len({round(a, 12) for a in m.module_angles_rad}) == 1
    fk = forward_kinematics(CONFIG, m.wheel_speeds_mps, m.module_angles_rad, m.steer_rates_radps)
    assert (fk.vx_mps, fk.vy_mps, fk.w_radps) == pytest.approx(m.twist, abs=TOL)
    assert fk.slip_mps == pytest.approx(0.0, abs=TOL)


@pytest.mark.parametrize(
    ("w", "icr"),
    [(0.5, (0.0, 1.5)), (-0.8, (2.0, -1.0)), (1.0, (0.0, 0.0)), (0.3, (-0.5, 0.7))],
)
def test_eq11_12_rotating_body_module_radii_and_wheel_speeds(
    w: float, icr: tuple[float, float]
) -> None:
    m = rotating_body_mode(CONFIG, w, *icr)
    # R is the vector from the ICR to the centroid; A, B, C from the centroid to the pivots.
    Rv = (-icr[0], -icr[1])
    pivots = list(zip(G.pivots_x_m, G.pivots_y_m, strict=True))
    for i, A in enumerate(pivots):
        # (11) R_mod_i = R + A_i
        Rmod = (Rv[0] + A[0], Rv[1] + A[1])
        r = math.hypot(*Rmod)
        assert m.module_radii_m[i] == pytest.approx(r, abs=TOL)
        # The module is perpendicular to R_mod and its speed is omega * |R_mod|.
        a = m.module_angles_rad[i]
        assert math.cos(a) * Rmod[0] + math.sin(a) * Rmod[1] == pytest.approx(0.0, abs=TOL)
        s = m.module_speeds_mps[i]
        assert abs(s) == pytest.approx(abs(w) * r, abs=TOL)
        # (12) vL,R = omega (R_mod -/+ D/2) with the module's signed radius in ENU; every
        # module turns with the body, so its yaw rate is the body's.
        vL, vR = m.wheel_speeds_mps[2 * i], m.wheel_speeds_mps[2 * i + 1]
        signed_r = s / w
        assert vL == pytest.approx(w * (signed_r - D / 2), abs=TOL)
        assert vR == pytest.approx(w * (signed_r + D / 2), abs=TOL)
        assert (vR - vL) / D == pytest.approx(w, abs=TOL)
    assert m.steer_rates_radps == (0.0, 0.0, 0.0)  # angles fixed relative to the body
    fk = forward_kinematics(CONFIG, m.wheel_speeds_mps, m.module_angles_rad)
    assert (fk.vx_mps, fk.vy_mps, fk.w_radps) == pytest.approx(m.twist, abs=TOL)


def test_eq11_12_differs_from_eq8_by_per_module_radii() -> None:
    # Same omega and ICR distance: eq. 8 gives every module the body's radius, eq. 12 its own.
    V, R = 0.6, 1.2
    const = constant_orientation_mode(CONFIG, V, R)
    rot = rotating_body_mode(CONFIG, V / R, 0.0, R)  # ICR R to the left of +x motion
    assert const.module_radii_m == (R, R, R)
    assert len({round(r, 9) for r in rot.module_radii_m}) == 3
    assert rot.twist == pytest.approx(twist_from_icr(V, R))


def test_icr_form_straight_when_radius_is_infinite() -> None:
    assert twist_from_icr(1.0, math.inf) == (1.0, 0.0, 0.0)
    vx, vy, w = twist_from_icr(1.0, 2.0, math.pi / 2)
    assert (vx, vy, w) == pytest.approx((0.0, 1.0, 0.5), abs=TOL)
