"""Linear segments with parabolic blends (trapezoidal speed) for one leg, as pure functions.

For a leg of length D at cruise speed v and blend acceleration a, the blend lasts v/a; when
D < v^2/a there is no cruise and the profile is triangular with peak speed sqrt(a D). Speed is
zero at both ends, which matches the paper's pause at each waypoint.
"""

from __future__ import annotations

import math
from typing import NamedTuple


class Profile(NamedTuple):
    """A trapezoidal profile: total time, blend time, peak speed, length."""

    duration_s: float
    blend_s: float
    peak_mps: float
    length_m: float
    accel_mps2: float


def profile(length_m: float, speed_mps: float, accel_mps2: float) -> Profile:
    """Plan the trapezoid (or triangle) that covers ``length_m`` from rest to rest."""
    d = max(length_m, 0.0)
    if d == 0.0:
        return Profile(0.0, 0.0, 0.0, 0.0, accel_mps2)
    if d >= speed_mps * speed_mps / accel_mps2:
        tb = speed_mps / accel_mps2
        return Profile(d / speed_mps + tb, tb, speed_mps, d, accel_mps2)
    vp = math.sqrt(accel_mps2 * d)
    tb = vp / accel_mps2
    return Profile(2.0 * tb, tb, vp, d, accel_mps2)


def sample(p: Profile, t_s: float) -> tuple[float, float]:
    """Return (distance along the leg m, speed m/s) at time ``t_s`` since the leg started."""
    return sample_at(p.duration_s, p.blend_s, p.peak_mps, p.length_m, p.accel_mps2, t_s)


def sample_at(
    duration_s: float,
    blend_s: float,
    peak_mps: float,
    length_m: float,
    accel_mps2: float,
    t_s: float,
) -> tuple[float, float]:
    """Return :func:`sample` of a profile given by its fields (plain floats: no boxing)."""
    if t_s <= 0.0:
        return 0.0, 0.0
    if t_s >= duration_s:
        return length_m, 0.0
    a, tb, vp = accel_mps2, blend_s, peak_mps
    if t_s < tb:
        return 0.5 * a * t_s * t_s, a * t_s
    tr = duration_s - t_s
    if tr < tb:
        return length_m - 0.5 * a * tr * tr, a * tr
    return 0.5 * a * tb * tb + vp * (t_s - tb), vp
