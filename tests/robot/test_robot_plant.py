"""The closed drive loop: controller + plant, motors, steering, brake."""

import math

import pytest

from weed_core.robot import DriveController, Robot, RobotConfig, RobotPlant, p_steer_rate

CONFIG = RobotConfig()
DT = CONFIG.dt_s


def drive(robot: Robot, vx: float, vy: float, w: float, seconds: float) -> float:
    """Step the robot with a constant body twist; return the largest slip seen."""
    worst = 0.0
    for _ in range(round(seconds / DT)):
        worst = max(worst, robot.step(vx, vy, w, DT).slip_mps)
    return worst


def test_closed_loop_straight_ahead_reaches_speed_without_slip() -> None:
    robot = Robot(CONFIG)
    slip = drive(robot, 1.0, 0.0, 0.0, 2.0)
    assert robot.plant.twist.vx_mps == pytest.approx(1.0, abs=1e-6)
    assert slip < 1e-9
    # Motors ramp at the acceleration limit (6 m/s^2), then a lag: ~1.9 m in 2 s.
    assert 1.8 < robot.plant.x_m < 1.95 and robot.plant.y_m == pytest.approx(0.0, abs=1e-9)


def test_closed_loop_strafe_left_turns_the_modules_first() -> None:
    robot = Robot(CONFIG)
    drive(robot, 0.0, 0.5, 0.0, 2.0)
    assert robot.plant.module_angles_rad == pytest.approx([math.pi / 2] * 3, abs=1e-3)
    assert robot.plant.twist.vy_mps == pytest.approx(0.5, abs=1e-4)
    assert robot.plant.yaw_rad == pytest.approx(0.0, abs=1e-2)


def test_closed_loop_rotate_in_place_keeps_the_centroid() -> None:
    robot = Robot(CONFIG)
    robot.start_rolling(0.0, 0.0, 1.0)
    slip = drive(robot, 0.0, 0.0, 1.0, 2.0)
    assert slip < 1e-6
    assert robot.plant.yaw_rad == pytest.approx(2.0, abs=1e-6)
    assert math.hypot(robot.plant.x_m, robot.plant.y_m) < 1e-9


def test_speed_limit_factor_caps_the_wheels() -> None:
    robot = Robot(CONFIG)
    drive(robot, 2.0, 0.0, 0.0, 2.0)
    assert robot.plant.twist.vx_mps == pytest.approx(2.0, abs=1e-6)
    robot2 = Robot(CONFIG)
    for _ in range(100):
        robot2.step(2.0, 0.0, 0.0, DT, speed_limit_factor=0.25)
    assert max(abs(v) for v in robot2.plant.wheel_speeds_mps) == pytest.approx(0.725, abs=1e-6)
    robot3 = Robot(CONFIG)
    drive(robot3, 0.0, 0.0, 0.0, 0.1)
    for _ in range(50):
        robot3.step(1.0, 0.0, 0.0, DT, speed_limit_factor=0.0)
    assert robot3.plant.x_m == 0.0  # k = 0: the paper's complete stop


def test_motor_is_a_rate_limited_first_order_lag() -> None:
    plant = RobotPlant(CONFIG)
    plant.step((1.0,) * 6, DT)
    # One step: the lag asks for (1 - e^-0.4) = 0.33 m/s; the 6 m/s^2 limit allows 0.12.
    assert plant.wheel_speeds_mps == pytest.approx([0.12] * 6, abs=1e-12)
    plant2 = RobotPlant(CONFIG, wheel_speeds_mps=(0.95,) * 6)
    plant2.step((1.0,) * 6, DT)
    lag = 0.95 + 0.05 * (1 - math.exp(-DT / CONFIG.motor.time_constant_s))
    assert plant2.wheel_speeds_mps == pytest.approx([lag] * 6, abs=1e-12)
    plant3 = RobotPlant(CONFIG, wheel_speeds_mps=(2.9,) * 6)
    plant3.step((9.0,) * 6, DT)
    assert plant3.wheel_speeds_mps == pytest.approx([2.9] * 6)  # max wheel speed


def test_module_angle_integrates_wheel_difference_minus_body_rate() -> None:
    plant = RobotPlant(CONFIG, wheel_speeds_mps=(-0.3, 0.3, 0.0, 0.0, 0.0, 0.0))
    plant.step((-0.3, 0.3, 0.0, 0.0, 0.0, 0.0), DT)
    # Module 1 spins on its pivot: (vR - vL)/D = 4 rad/s; the body barely moves.
    twist = plant.twist
    rate = 0.6 / CONFIG.module_track_m - twist.w_radps
    assert plant.steer_rates_radps[0] == pytest.approx(rate, abs=1e-12)
    assert plant.module_angles_rad[0] == pytest.approx(rate * DT, abs=1e-12)
    assert abs(twist.w_radps) < 1e-12  # a spinning module alone does not turn the body


def test_brake_locks_the_module_angle() -> None:
    robot = Robot(CONFIG)
    robot.plant.set_brake(0, True)
    drive(robot, 0.0, 0.5, 0.0, 1.0)
    assert robot.plant.module_angles_rad[0] == 0.0
    assert robot.plant.module_angles_rad[1] == pytest.approx(math.pi / 2, abs=1e-3)
    out = robot.last_output
    assert out is not None and out.steer_rates_radps[0] == 0.0  # a braked module is not steered
    assert out.wheel_commands_mps[0] == pytest.approx(out.wheel_commands_mps[1], abs=1e-9)
    # Module 1 is held at 0 deg against a sideways command: it is dragged, which is slip.
    assert robot.plant.twist.slip_mps > 0.01
    robot.plant.set_brake(0, False)
    drive(robot, 0.0, 0.5, 0.0, 1.0)
    assert robot.plant.module_angles_rad[0] == pytest.approx(math.pi / 2, abs=1e-3)


def test_module_angles_never_leave_the_limits() -> None:
    robot = Robot(CONFIG)
    lim = CONFIG.module_angle_limit_rad
    for k in range(500):
        robot.step(math.cos(k * 0.05), math.sin(k * 0.037), math.sin(k * 0.02), DT)
        assert all(abs(a) <= lim for a in robot.plant.module_angles_rad)
        assert all(abs(a) <= lim for a in robot.last_output.target_angles_rad)  # type: ignore[union-attr]


def test_p_steer_law_is_proportional_then_saturated() -> None:
    assert p_steer_rate(0.1, 0.0, 15.0, 6.0) == pytest.approx(1.5)
    assert p_steer_rate(1.0, 0.0, 15.0, 6.0) == 6.0
    assert p_steer_rate(-1.0, 0.0, 15.0, 6.0) == -6.0


def test_pid_steering_removes_a_steady_offset() -> None:
    config = CONFIG.with_overrides({"steering": {"mode": "pid", "ki_per_s2": 20.0, "kd": 0.05}})
    robot = Robot(config)
    robot.plant.set_brake(0, False)
    drive(robot, 0.0, 0.3, 0.0, 2.0)
    assert robot.plant.module_angles_rad == pytest.approx([math.pi / 2] * 3, abs=1e-3)


def test_controller_flips_module_and_reverses_wheels_for_reverse_diagonal() -> None:
    controller = DriveController(CONFIG)
    out = controller.step(-1.0, 1.0, 0.0, (0.0, 0.0, 0.0), DT)
    assert out.flipped == (True, True, True)
    assert out.target_angles_rad == pytest.approx((-math.pi / 4,) * 3)
    assert out.target_speeds_mps == pytest.approx((-math.sqrt(2),) * 3)


def test_closed_loop_translation_while_rotating_settles_to_zero_slip() -> None:
    robot = Robot(CONFIG)
    drive(robot, 0.5, 0.2, 0.4, 3.0)
    twist = robot.plant.twist
    assert (twist.vx_mps, twist.vy_mps, twist.w_radps) == pytest.approx((0.5, 0.2, 0.4), abs=1e-6)
    assert twist.slip_mps < 1e-6


def test_closed_loop_command_dithering_across_90_deg_does_not_sweep_the_modules() -> None:
    robot = Robot(CONFIG)
    drive(robot, 0.05, 0.5, 0.0, 1.5)  # strafe left, modules near +84 deg
    start = list(robot.plant.module_angles_rad)
    assert all(a > math.radians(80) for a in start)
    lowest = math.inf
    for k in range(200):
        direction = math.radians(90 + 6 * math.sin(0.3 * k))  # 84..96 deg, across the limit
        robot.step(0.5 * math.cos(direction), 0.5 * math.sin(direction), 0.0, DT)
        lowest = min(lowest, *robot.plant.module_angles_rad)
        assert robot.last_output is not None and robot.last_output.flipped == (False,) * 3
    assert lowest > math.radians(80)  # never swung towards the other side
