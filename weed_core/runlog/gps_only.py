"""A track from GPS fixes alone (a real robot's log): position, and yaw from compass or course.

The local frame's origin is the log's mission origin when it has one, else its first fix (chosen
by the reader). Yaw comes from the compass, interpolated at the fix times (through the unwrapped
angle, so it does not swing the long way round at +-pi); without a compass it is the course over
ground, taken over steps of at least ``min_step_m`` so GPS noise while standing still does not
spin it. Everything the fixes cannot tell (modules, wheels, drivers, estimate) is NaN, and the
route index is -1 (unknown).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

F64 = npt.NDArray[np.float64]


def wrap(angle_rad: F64) -> F64:
    """Wrap angles to [-pi, pi)."""
    return np.asarray((angle_rad + np.pi) % (2.0 * np.pi) - np.pi, dtype=np.float64)


def course_over_ground(x_m: F64, y_m: F64, min_step_m: float = 1.0) -> F64:
    """Return the direction of travel (ENU yaw, rad) at each fix, NaN if it never moved.

    A fix takes the direction from the last anchor fix to the first later fix at least
    ``min_step_m`` away; fixes after the last such step keep the last direction.
    """
    n = len(x_m)
    yaw = np.full(n, np.nan)
    anchor = 0
    last = math.nan
    for i in range(1, n):
        dx, dy = x_m[i] - x_m[anchor], y_m[i] - y_m[anchor]
        if math.hypot(dx, dy) >= min_step_m:
            last = math.atan2(dy, dx)
            yaw[anchor:i] = last
            anchor = i
    yaw[anchor:] = last
    # before any movement the robot faced the way it then went
    finite = np.flatnonzero(np.isfinite(yaw))
    if len(finite):
        yaw[: finite[0]] = yaw[finite[0]]
    return yaw


def yaw_at(t_s: F64, comp_t_s: F64, comp_yaw_rad: F64) -> F64:
    """Interpolate compass yaw at the times ``t_s`` through the unwrapped angle."""
    ok = np.isfinite(comp_yaw_rad)
    if not ok.any():
        return np.full(len(t_s), np.nan)
    unwrapped = np.unwrap(comp_yaw_rad[ok])
    return wrap(np.interp(t_s, comp_t_s[ok], unwrapped))


def gps_track(gps_t_s: F64, x_m: F64, y_m: F64, comp_t_s: F64, comp_yaw_rad: F64) -> dict[str, Any]:
    """Build the state-sample fields of RunData from GPS fixes (and compass, when present)."""
    n = len(gps_t_s)
    has_compass = len(comp_t_s) > 0
    yaw = yaw_at(gps_t_s, comp_t_s, comp_yaw_rad) if has_compass else course_over_ground(x_m, y_m)

    def nan(*shape: int) -> F64:
        return np.full((n, *shape), np.nan)

    return {
        "t_s": gps_t_s.copy(),
        "x_m": x_m.copy(),
        "y_m": y_m.copy(),
        "yaw_rad": yaw,
        "est_x_m": nan(),
        "est_y_m": nan(),
        "est_yaw_rad": nan(),
        "module_angles_rad": nan(3),
        "module_target_angles_rad": nan(3),
        "wheel_speeds_mps": nan(6),
        "body_vx_mps": nan(),
        "body_vy_mps": nan(),
        "body_w_radps": nan(),
        "slip_mps": nan(),
        "driver_temps_c": nan(6),
        "derate_factor": nan(),
        "speed_scale_k": nan(),
        "route_index": np.full(n, -1, dtype=np.int64),
        "mode": [""] * n,
    }
