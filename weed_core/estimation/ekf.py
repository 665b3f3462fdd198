"""An extended Kalman filter for the planar pose, in plain Python for the 50 Hz loop.

The filter state is [x, y, yaw] (local ENU metres, rad CCW from east) with a 3x3 covariance;
the body twist [vx, vy, w] is the control input, measured every step by wheel odometry
(vx, vy, and w fused by inverse variance with the gyro), so the estimate the guidance sees is
the full [x, y, yaw, vx, vy, w]. GPS fixes update x, y; compass readings update yaw. The
covariance lives as six scalars: numpy's per-call overhead on 3x3 arrays costs more than the
arithmetic (measured: ~1 us per numpy op against ~0.05 us per float op).
"""

from __future__ import annotations

import math
from typing import Final, Protocol

from weed_core.geo import wrap_pi

_hypot: Final = math.hypot  # no mypyc primitive: a static spares the lookup in math per call


class PoseEstimator(Protocol):
    """What the guidance reads and the runner feeds."""

    x: float
    y: float
    yaw: float
    vx: float
    vy: float
    w: float

    def predict(self, vx: float, vy: float, w_odo: float, w_gyro: float, dt_s: float) -> None:
        """Advance by one control step with the measured body twist."""

    def update_gps(self, x_m: float, y_m: float) -> None:
        """Fuse one GPS fix (local metres)."""

    def update_compass(self, yaw_rad: float) -> None:
        """Fuse one compass heading."""


class PoseFilter:
    """EKF over [x, y, yaw] with odometry/gyro prediction and GPS/compass updates.

    Parameters
    ----------
    gps_sigma_m : per-axis GPS error used as measurement noise (white + bias), m
    compass_sigma_rad : compass noise plus bias, rad
    pos_q_m2ps : position process noise per metre travelled and second (wheel slip), m^2/s
    yaw_q_rad2ps : heading process noise per second, rad^2/s
    odo_w_var, gyro_w_var : variances of the two yaw-rate measurements, (rad/s)^2
    """

    def __init__(
        self,
        x_m: float,
        y_m: float,
        yaw_rad: float,
        gps_sigma_m: float,
        compass_sigma_rad: float,
        pos_q_m2ps: float = 0.02,
        yaw_q_rad2ps: float = 1e-4,
        odo_w_var: float = 4e-3,
        gyro_w_var: float = 2.5e-5,
    ) -> None:
        self.x, self.y, self.yaw = x_m, y_m, yaw_rad
        self.vx = self.vy = self.w = 0.0
        self.r_gps = max(gps_sigma_m, 0.05) ** 2
        self.r_cmp = max(compass_sigma_rad, 1e-3) ** 2
        self.qp = pos_q_m2ps
        self.qy = yaw_q_rad2ps
        self._wo = gyro_w_var / (odo_w_var + gyro_w_var)  # weight of odometry's w
        s = self.r_gps
        self.p00, self.p01, self.p02, self.p11, self.p12, self.p22 = s, 0.0, 0.0, s, 0.0, 0.01

    def predict(self, vx: float, vy: float, w_odo: float, w_gyro: float, dt_s: float) -> None:
        """Advance by one control step with the measured body twist."""
        w = self._wo * w_odo + (1.0 - self._wo) * w_gyro
        self.vx, self.vy, self.w = vx, vy, w
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        gx, gy = (c * vx - s * vy) * dt_s, (s * vx + c * vy) * dt_s
        self.x += gx
        self.y += gy
        yaw = self.yaw + w * dt_s
        self.yaw = wrap_pi(yaw) if (yaw > math.pi or yaw < -math.pi) else yaw
        a, b = -gy, gx  # d(x, y)/d(yaw) over the step
        p02, p12, p22 = self.p02, self.p12, self.p22
        q = self.qp * (_hypot(vx, vy) + 0.05) * dt_s
        self.p00 += 2.0 * a * p02 + a * a * p22 + q
        self.p01 += a * p12 + b * p02 + a * b * p22
        self.p11 += 2.0 * b * p12 + b * b * p22 + q
        self.p02 = p02 + a * p22
        self.p12 = p12 + b * p22
        self.p22 = p22 + self.qy * dt_s

    def update_gps(self, x_m: float, y_m: float) -> None:
        """Fuse one GPS fix (local metres)."""
        p00, p01, p02, p11, p12, p22 = self.p00, self.p01, self.p02, self.p11, self.p12, self.p22
        r = self.r_gps
        s00, s01, s11 = p00 + r, p01, p11 + r
        det = s00 * s11 - s01 * s01
        i00, i01, i11 = s11 / det, -s01 / det, s00 / det
        # K = P H^T S^-1, rows for x, y, yaw
        k00, k01 = p00 * i00 + p01 * i01, p00 * i01 + p01 * i11
        k10, k11 = p01 * i00 + p11 * i01, p01 * i01 + p11 * i11
        k20, k21 = p02 * i00 + p12 * i01, p02 * i01 + p12 * i11
        ex, ey = x_m - self.x, y_m - self.y
        self.x += k00 * ex + k01 * ey
        self.y += k10 * ex + k11 * ey
        self.yaw = wrap_pi(self.yaw + k20 * ex + k21 * ey)
        # P <- P - K (H P); H P is the first two rows of P
        self.p00 = p00 - (k00 * p00 + k01 * p01)
        self.p01 = p01 - (k00 * p01 + k01 * p11)
        self.p02 = p02 - (k00 * p02 + k01 * p12)
        self.p11 = p11 - (k10 * p01 + k11 * p11)
        self.p12 = p12 - (k10 * p02 + k11 * p12)
        self.p22 = p22 - (k20 * p02 + k21 * p12)

    def update_compass(self, yaw_rad: float) -> None:
        """Fuse one compass heading."""
        p02, p12, p22 = self.p02, self.p12, self.p22
        s = p22 + self.r_cmp
        k0, k1, k2 = p02 / s, p12 / s, p22 / s
        e = wrap_pi(yaw_rad - self.yaw)
        self.x += k0 * e
        self.y += k1 * e
        self.yaw = wrap_pi(self.yaw + k2 * e)
        self.p00 -= k0 * p02
        self.p01 -= k0 * p12
        self.p02 -= k0 * p22
        self.p11 -= k1 * p12
        self.p12 -= k1 * p22
        self.p22 -= k2 * p22

    @property
    def sigma_pos_m(self) -> float:
        """One-sigma position uncertainty (root of the mean axis variance), m."""
        return math.sqrt(max(0.5 * (self.p00 + self.p11), 0.0))


class TruthEstimator:
    """Perfect sensing: the estimate is the truth the runner hands in each step."""

    def __init__(self, x_m: float, y_m: float, yaw_rad: float) -> None:
        self.x, self.y, self.yaw = x_m, y_m, yaw_rad
        self.vx = self.vy = self.w = 0.0

    def set_truth(
        self, x_m: float, y_m: float, yaw_rad: float, vx: float, vy: float, w: float
    ) -> None:
        """Copy the true pose and twist."""
        self.x, self.y, self.yaw, self.vx, self.vy, self.w = x_m, y_m, yaw_rad, vx, vy, w

    def predict(self, vx: float, vy: float, w_odo: float, w_gyro: float, dt_s: float) -> None:
        """Do nothing: the runner sets the truth."""

    def update_gps(self, x_m: float, y_m: float) -> None:
        """Ignore."""

    def update_compass(self, yaw_rad: float) -> None:
        """Ignore."""
