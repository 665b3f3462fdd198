"""Replay time: the robot's pose at any instant, event stepping, playback speeds.

Pure functions over :class:`~weed_core.runlog.data.RunData` arrays. Times are seconds since
mission start; yaw and module angles radians, CCW positive. At a logged sample time the pose is
exactly the logged one; between samples positions and angles are interpolated linearly (yaw
along the short way round), except across a module flip (a jump of more than 90 deg), where the
earlier sample holds so a flipping module is not drawn sweeping through the body.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from weed_core.runlog.data import RunData

SPEEDS: tuple[float, ...] = (0.1, 0.25, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0)


@dataclass(frozen=True)
class Pose:
    """Where the robot is: local ENU metres, yaw CCW from east, module angles to the body."""

    t_s: float
    x_m: float
    y_m: float
    yaw_rad: float
    module_angles_rad: tuple[float, float, float]


def _wrap(a: float) -> float:
    return math.remainder(a, 2.0 * math.pi)


def pose_at(data: RunData, t_s: float) -> Pose:
    """Return the robot's pose at a time, clamped to the run's first and last sample."""
    t = data.t_s
    n = len(t)
    if n == 0:
        return Pose(t_s, 0.0, 0.0, 0.0, (0.0, 0.0, 0.0))
    i = int(np.searchsorted(t, t_s, side="right")) - 1
    if i < 0:
        i, frac = 0, 0.0
    elif i >= n - 1:
        i, frac = n - 1, 0.0
    else:
        dt = float(t[i + 1] - t[i])
        frac = float((t_s - t[i]) / dt) if dt > 0 else 0.0
    j = min(i + 1, n - 1)
    x = float(data.x_m[i] + (data.x_m[j] - data.x_m[i]) * frac)
    y = float(data.y_m[i] + (data.y_m[j] - data.y_m[i]) * frac)
    yaw = float(data.yaw_rad[i] + _wrap(float(data.yaw_rad[j] - data.yaw_rad[i])) * frac)
    a0 = data.module_angles_rad[i]
    a1 = data.module_angles_rad[j]
    angles: list[float] = []
    for k in range(3):
        lo, hi = float(a0[k]), float(a1[k])
        if not math.isfinite(lo):
            angles.append(0.0)  # a log without module angles: draw modules straight
        elif not math.isfinite(hi) or abs(hi - lo) > math.pi / 2:
            angles.append(lo)
        else:
            angles.append(lo + (hi - lo) * frac)
    return Pose(float(t_s), x, y, _wrap(yaw), (angles[0], angles[1], angles[2]))


def next_event_time(event_times_s: npt.NDArray[np.float64], t_s: float) -> float | None:
    """Return the first event time strictly after t (with a millisecond of slack), or None."""
    i = int(np.searchsorted(event_times_s, t_s + 1e-3, side="right"))
    return float(event_times_s[i]) if i < len(event_times_s) else None


def previous_event_time(event_times_s: npt.NDArray[np.float64], t_s: float) -> float | None:
    """Return the last event time strictly before t (with a millisecond of slack), or None."""
    i = int(np.searchsorted(event_times_s, t_s - 1e-3, side="left")) - 1
    return float(event_times_s[i]) if i >= 0 else None


def speed_label(speed: float) -> str:
    """Format a playback speed as the GUI shows it (``"0.25x"``)."""
    return f"{speed:g}x"


def parse_speed(label: str) -> float:
    """Parse a speed label back to a factor, refusing anything outside 0.1x..50x."""
    value = float(label.rstrip("x"))
    if not SPEEDS[0] <= value <= SPEEDS[-1]:
        raise ValueError(f"speed {label!r} is outside {SPEEDS[0]:g}x..{SPEEDS[-1]:g}x")
    return value
