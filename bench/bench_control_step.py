"""Print the cost of one control step and plain Python against numpy for 3-module arithmetic.

Run: ``.venv/bin/python bench/bench_control_step.py`` (or ``make bench``). Target: a control
step (IK + module control + plant) of at most 20 us on one core, so a one-hour mission at 50 Hz
(180 000 steps) costs a few seconds.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from weed_core.robot import (
    Robot,
    RobotConfig,
    forward_kinematics,
    geometry_of,
    module_targets,
    wheel_speeds,
)

CONFIG = RobotConfig()
G = geometry_of(CONFIG)
DT = CONFIG.dt_s


def best_us(fn: Callable[[int], None], n: int, repeats: int = 5) -> float:
    """Return the best of ``repeats`` runs of ``fn(n)``, in microseconds per iteration."""
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn(n)
        best = min(best, time.perf_counter() - t0)
    return best / n * 1e6


def control_steps(thermal: bool) -> Callable[[int], None]:
    robot = Robot(CONFIG)

    def run(n: int) -> None:
        for k in range(n):
            # A twist that keeps changing so the modules keep steering (no cached fast path).
            s = math.sin(k * 0.01)
            robot.step(0.8 * s, 0.5, 0.3 * s, DT, thermal=thermal)

    return run


def python_kinematics(n: int) -> None:
    angles = (0.1, -0.2, 0.3)
    for k in range(n):
        t = module_targets(G, 0.5, 0.2 + 1e-6 * k, 0.3, angles)
        v = wheel_speeds(G, t.speeds_mps, 0.3, (0.1, 0.0, -0.1))
        forward_kinematics(G, v, t.angles_rad)


PX = np.asarray(G.pivots_x_m)
PY = np.asarray(G.pivots_y_m)
INV = np.asarray(G.fk_inverses[0])


def numpy_kinematics(n: int) -> None:
    h = G.half_track_m
    steer = np.array([0.1, 0.0, -0.1])
    for k in range(n):
        vx, vy, w = 0.5, 0.2 + 1e-6 * k, 0.3
        ux = vx - w * PY
        uy = vy + w * PX
        ang = np.arctan2(uy, ux)
        flip = np.abs(ang) > math.pi / 2
        ang = np.where(flip, ang - np.sign(ang) * math.pi, ang)
        s = np.hypot(ux, uy) * np.where(flip, -1.0, 1.0)
        d = h * (w + steer)
        v = np.stack([s - d, s + d], axis=1).ravel()
        # forward kinematics: rolling speeds along the module axes, least squares
        sm = 0.5 * (v[0::2] + v[1::2])
        bx, by = sm * np.cos(ang), sm * np.sin(ang)
        rhs = np.array([bx.sum(), by.sum(), (-PY * bx + PX * by).sum()])
        twist = INV @ rhs
        ex = twist[0] - twist[2] * PY - bx
        ey = twist[1] + twist[2] * PX - by
        math.sqrt(float((ex * ex + ey * ey).sum()) / 3.0)


def main() -> None:
    period_us = 1e6 / CONFIG.control_rate_hz
    print(
        f"control rate {CONFIG.control_rate_hz:.0f} Hz: {period_us:.0f} us of robot time per step"
    )
    for label, thermal in (("IK + module control + plant", False), ("... + driver thermal", True)):
        us = best_us(control_steps(thermal), 20_000)
        print(
            f"{label:34s} {us:7.2f} us/step  real-time factor {period_us / us:8.0f}x  "
            f"one simulated hour {3600 * CONFIG.control_rate_hz * us * 1e-6:5.2f} s"
        )
    py = best_us(python_kinematics, 20_000)
    nu = best_us(numpy_kinematics, 5_000)
    print(f"3-module IK + wheels + FK, plain Python {py:7.2f} us")
    print(f"3-module IK + wheels + FK, numpy        {nu:7.2f} us  ({nu / py:.1f}x slower)")
    target = 20.0
    us = best_us(control_steps(False), 20_000)
    verdict = "meets" if us <= target else "MISSES"
    print(f"target <= {target:.0f} us per control step: {verdict} ({us:.2f} us)")


if __name__ == "__main__":
    main()
