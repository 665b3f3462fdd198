"""Quaternions about +z for the angles of a state sample (pose, estimate, module pivots)."""

from __future__ import annotations

import math


def half(angle_rad: float) -> tuple[float, float]:
    """Return (z, w) of the rotation by ``angle_rad`` about +z.

    An infinite angle (which ``math.sin`` refuses) gives NaN components, so a broken sample is
    still logged rather than stopping the run.
    """
    if math.isinf(angle_rad):
        return math.nan, math.nan
    h = 0.5 * angle_rad
    return math.sin(h), math.cos(h)
