"""Quaternions about +z for the angles of a state sample, shared by both encoders."""

from __future__ import annotations

import math

from weed_core.sim.recorder import StateSample

Halves = tuple[float, float, float, float, float, float, float, float, float, float]


def _half(angle_rad: float) -> tuple[float, float]:
    if math.isinf(angle_rad):
        return math.nan, math.nan
    return math.sin(0.5 * angle_rad), math.cos(0.5 * angle_rad)


def rotations(s: StateSample) -> Halves:
    """Return (z, w) of the body yaw, the estimated yaw and modules 1..3, flattened.

    An infinite angle (which ``math.sin`` refuses) gives NaN components, so a broken sample is
    still logged rather than stopping the run.
    """
    a1, a2, a3 = s.module_angles_rad
    try:
        h, e = 0.5 * s.yaw_rad, 0.5 * s.est_yaw_rad
        h1, h2, h3 = 0.5 * a1, 0.5 * a2, 0.5 * a3
        return (
            math.sin(h),
            math.cos(h),
            math.sin(e),
            math.cos(e),
            math.sin(h1),
            math.cos(h1),
            math.sin(h2),
            math.cos(h2),
            math.sin(h3),
            math.cos(h3),
        )
    except ValueError:
        parts = [_half(a) for a in (s.yaw_rad, s.est_yaw_rad, a1, a2, a3)]
        return (
            parts[0][0],
            parts[0][1],
            parts[1][0],
            parts[1][1],
            parts[2][0],
            parts[2][1],
            parts[3][0],
            parts[3][1],
            parts[4][0],
            parts[4][1],
        )
