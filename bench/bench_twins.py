"""Print ns per call of the control step's per-module helpers and of the steps that call them.

Issue 14 asked whether the hand-unrolled twins of the kinematics (``drive._module``, the unrolled
motor lags and module turns of ``RobotPlant.step``, the unrolled ``drive._lead``) are worth
keeping once the hot path is compiled. Run this against a tree that has them and one that has
the readable helpers instead (``kinematics.module_command``, ``plant._lag``, ``plant._turn``,
``drive._led``), both built with mypyc, and compare the figures; forms a tree lacks are skipped.

Usage: ``PYTHONPATH=TREE python bench/bench_twins.py [--n N]`` (compiled unless
``WEED_PURE_PYTHON=1``; the line "build:" says which ran). CPU time, best of 5.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from collections.abc import Callable

from weed_core import _native
from weed_core.robot import drive, kinematics, plant
from weed_core.robot.config import RobotConfig
from weed_core.robot.drive import DriveController, Robot
from weed_core.robot.kinematics import geometry_of
from weed_core.robot.plant import RobotPlant
from weed_core.robot.thermal import DriverThermal

CONFIG = RobotConfig()
G = geometry_of(CONFIG)
DT = CONFIG.dt_s
LIM, HYS = G.angle_limit_rad, G.flip_hysteresis_rad


def best_ns(fn: Callable[[int], None], n: int, repeats: int = 5) -> float:
    """Return the best of ``repeats`` CPU-timed runs of ``fn(n)``, ns per iteration."""
    best = math.inf
    for _ in range(repeats):
        t0 = time.process_time()
        fn(n)
        best = min(best, time.process_time() - t0)
    return best / n * 1e9


def loop_overhead(n: int) -> None:
    """Run the bare timing loop (subtracted mentally: the floor of every figure)."""
    for _ in range(n):
        pass


def cases() -> list[tuple[str, Callable[[int], None]]]:
    """Return the (label, timed loop) pairs this tree can run."""
    out: list[tuple[str, Callable[[int], None]]] = [("empty loop", loop_overhead)]
    module_fn = getattr(kinematics, "module_command", None)
    if module_fn is not None:

        def helper(n: int) -> None:
            f = module_fn
            for k in range(n):
                f(0.5, 0.3 + k * 1e-9, 0.4, LIM, HYS)

        out.append(("kinematics.module_command (per module)", helper))
    twin = getattr(drive, "_module", None)
    if twin is not None:

        def unrolled(n: int) -> None:
            f = twin
            for k in range(n):
                f(0.5, 0.3 + k * 1e-9, 0.4, LIM, LIM + HYS)

        out.append(("drive._module (unrolled twin)", unrolled))
    lead = drive._lead
    lead_form = "per-wheel _led" if hasattr(drive, "_led") else "unrolled"
    w6 = (0.5, 0.52, 0.48, 0.51, 0.49, 0.5)
    l6 = (0.49, 0.5, 0.47, 0.5, 0.5, 0.49)

    def leads(n: int) -> None:
        for _ in range(n):
            lead(w6, l6, 6.0, 0.3, 2.0)

    out.append((f"drive._lead ({lead_form})", leads))
    ctl = DriveController(CONFIG)

    def control(n: int) -> None:
        for k in range(n):
            s = math.sin(k * 0.01)
            ctl.step(0.8 * s, 0.5, 0.3 * s, (0.1, 0.2, -0.1), DT)

    out.append(("DriveController.step", control))
    p = RobotPlant(CONFIG)
    form = "per-wheel _lag/_turn" if hasattr(plant, "_lag") else "unrolled"

    def plant_steps(n: int) -> None:
        for k in range(n):
            s = math.sin(k * 0.01)
            p.step((0.5 * s, 0.6, 0.5, 0.4 * s, 0.5, 0.6), DT)

    out.append((f"RobotPlant.step ({form})", plant_steps))
    th = DriverThermal(CONFIG)

    def loads(n: int) -> None:
        for k in range(n):
            s = 0.5 + 0.1 * math.sin(k * 0.01)
            th.load((s, s, s, s, s, s), DT)

    out.append(("DriverThermal.load", loads))
    robot = Robot(CONFIG)

    def robot_steps(n: int) -> None:
        for k in range(n):
            s = math.sin(k * 0.01)
            robot.step(0.8 * s, 0.5, 0.3 * s, DT, thermal=False)

    out.append(("Robot.step (controller + plant)", robot_steps))
    return out


def main() -> int:
    """Print each case's ns per call."""
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=200_000)
    args = ap.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    build = _native.mode()
    print("build:", "compiled (mypyc)" if build == "compiled" else f"plain Python: {build}")
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    for label, fn in cases():
        print(f"{label:45s} {best_ns(fn, args.n):8.0f} ns/call")
    return 0


if __name__ == "__main__":
    sys.exit(main())
