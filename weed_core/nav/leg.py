"""One blended leg: a trapezoidal reference along the line, tracked with cross-track correction.

The line runs from the *estimated* position at the leg's start to the next waypoint (as the
paper's robot did), so with noisy fixes and close waypoints each new line starts off by the
estimate's error: that is where the zig-zag of qualifying 1 comes from. The reference's clock
runs at the speed scale (sonar k, derating) and stops when the robot lags too far behind it,
so a robot held back by an obstacle is not chased by a reference that has run away.
"""

from __future__ import annotations

import math
from typing import Final

from weed_core.geo import LocalFrame
from weed_core.mission.model import HeadingMode
from weed_core.nav.heading import HeadingControl
from weed_core.nav.lspb import Profile, profile, sample_at

# Final: compiled, constants (a plain module name is a dict lookup at each use).
ALONG_GAIN_PER_S: Final = 1.0  # along-track position error -> speed, 1/s
CROSS_GAIN_PER_S: Final = 1.0  # cross-track error -> lateral speed, 1/s
MAX_LAG_M: Final = 1.5  # the reference waits when the robot lags further than this, m
_hypot: Final = math.hypot  # no mypyc primitive: a static spares the lookup in math per call


class Leg:
    """Track a straight leg with a trapezoidal speed profile and a heading mode."""

    def __init__(
        self,
        start_xy: tuple[float, float],
        end_xy: tuple[float, float],
        speed_mps: float,
        accel_mps2: float,
        heading: HeadingMode,
        start_yaw_rad: float,
        frame: LocalFrame,
        radius_m: float,
    ) -> None:
        self.sx, self.sy = start_xy
        self.ex, self.ey = end_xy
        dx, dy = self.ex - self.sx, self.ey - self.sy
        self.length_m = math.hypot(dx, dy)
        if self.length_m > 1e-9:
            self.ux, self.uy = dx / self.length_m, dy / self.length_m
        else:
            self.ux, self.uy = math.cos(start_yaw_rad), math.sin(start_yaw_rad)
        self.track_rad = math.atan2(self.uy, self.ux)
        self.speed_mps = speed_mps
        self.profile: Profile = profile(self.length_m, speed_mps, accel_mps2)
        # The profile's numbers as plain floats (compiled, a NamedTuple's fields are boxed).
        p = self.profile
        self._p = (p.duration_s, p.blend_s, p.peak_mps, p.length_m, p.accel_mps2)
        self.heading = HeadingControl(heading, self.track_rad, start_yaw_rad, frame)
        self.radius_m = radius_m
        self.tau_s = 0.0  # reference clock, runs at the speed scale
        self.t_s = 0.0  # wall clock of the leg (for panning)

    def step(
        self, x: float, y: float, yaw: float, scale: float, dt_s: float, max_w: float
    ) -> tuple[float, float, float, bool]:
        """Return (world vx, world vy, yaw rate, arrived) for this step from the estimate."""
        px, py = x - self.sx, y - self.sy
        s_est = px * self.ux + py * self.uy
        e_cross = -px * self.uy + py * self.ux
        duration, blend, peak, length, accel = self._p
        s_ref, v_ref = sample_at(duration, blend, peak, length, accel, self.tau_s)
        if s_ref - s_est < MAX_LAG_M:
            self.tau_s += dt_s * scale
        self.t_s += dt_s
        vmax = self.speed_mps * scale
        done_ref = self.tau_s >= duration
        # The distance to the end matters only once the reference is done (hypot is a call).
        if done_ref and _hypot(self.ex - x, self.ey - y) <= self.radius_m:
            return 0.0, 0.0, 0.0, True
        if done_ref:
            v_al = ALONG_GAIN_PER_S * (self.length_m - s_est)
        else:
            v_al = v_ref * scale + ALONG_GAIN_PER_S * (s_ref - s_est)
        v_cr = -CROSS_GAIN_PER_S * e_cross
        vx, vy = limit_speed(v_al * self.ux - v_cr * self.uy, v_al * self.uy + v_cr * self.ux, vmax)
        w = self.heading.command(self.t_s, dt_s, x, y, yaw, max_w)
        return vx, vy, w, False


def limit_speed(vx: float, vy: float, vmax: float) -> tuple[float, float]:
    """Return (vx, vy) scaled down to length ``vmax`` when longer (unchanged if vmax <= 0).

    The same as ``v = hypot(vx, vy); if v > vmax > 0: scale by vmax / v``, bit for bit
    (tests/sim/test_sim_fast_paths.py), but hypot (a Python call in the compiled build, ~0.3 us) is
    taken only when the squared speed comes within 1e-9 of the limit's square: below that,
    hypot(vx, vy) <= vmax for certain. Below 1e-100 m/s the squares could underflow, and
    hypot decides.
    """
    if vmax > 0.0 and (vx * vx + vy * vy > vmax * vmax * (1.0 - 1e-9) or vmax < 1e-100):
        v = _hypot(vx, vy)
        if v > vmax:
            return vx * vmax / v, vy * vmax / v
    return vx, vy
