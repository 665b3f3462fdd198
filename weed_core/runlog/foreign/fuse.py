"""Turn a ROS log's fixes, poses and IMU into a run: odometry anchored to the map by GPS.

Odometry (or a pose or TF topic) is smooth and dense but lives in its own frame, whose x axis is
wherever the robot faced at start-up; GPS fixes are on the map but sparse and noisy. The track is
the odometry moved onto the map by the 2D rigid transform (rotation and translation, Kabsch)
that best fits the odometry, interpolated at the fix times, to the fixes; what drift is left
(wheel slip, a wrong wheel radius) is then taken out by the fixes' residuals averaged over
30 s windows, so GPS noise is not copied into the track. With fixes too close
together to tell a rotation, the IMU's yaw (ENU by REP 145) against the odometry's yaw gives it;
with no odometry the fixes are the track. The local frame's origin is the first fix (or the
origin the caller gives: the mission's).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import numpy.typing as npt

from weed_core.geo import LocalFrame
from weed_core.runlog.errors import EmptyLogError
from weed_core.runlog.foreign import kinds as k
from weed_core.runlog.foreign.sources import Collected

F64 = npt.NDArray[np.float64]
MIN_SPREAD_M = 5.0  # fixes closer together than this cannot tell the odometry's rotation [m]
DRIFT_WINDOW_S = 30.0  # odometry drift is corrected by the fixes averaged over this span [s]


@dataclass(frozen=True)
class Anchor:
    """How the odometry frame was put on the map: ENU = R(rotation) * odom + (dx, dy)."""

    rotation_rad: float
    dx_m: float
    dy_m: float
    fixes_used: int
    rms_m: float  # residual of the fixes against the anchored (and drift-corrected) odometry
    how: str  # "gps", "gps+imu", "gps-translation", "gps-only", "origin"
    drift_window_s: float = 0.0  # > 0: drift corrected over this window (see _correct_drift)
    rms_rigid_m: float = math.nan  # the residual of the rigid fit alone, before that

    def as_dict(self) -> dict[str, Any]:
        """Return the anchor as JSON-ready numbers for the run's notes."""
        return {
            "rotation_deg": round(math.degrees(self.rotation_rad), 3),
            "dx_m": round(self.dx_m, 3),
            "dy_m": round(self.dy_m, 3),
            "fixes_used": self.fixes_used,
            "rms_m": round(self.rms_m, 3) if math.isfinite(self.rms_m) else None,
            "how": self.how,
            "drift_window_s": self.drift_window_s,
            "rms_rigid_m": round(self.rms_rigid_m, 3) if math.isfinite(self.rms_rigid_m) else None,
        }


@dataclass(frozen=True)
class Track:
    """The fused run: state times and poses in the local frame, plus the sensors' arrays."""

    t0_ns: int
    frame: LocalFrame
    t_s: F64
    x_m: F64
    y_m: F64
    yaw_rad: F64
    gps: F64  # (M, 6): t_s, lat, lon, x_m, y_m, sigma_m
    imu: F64  # (K, 3): t_s, yaw_rad (ENU), gyro_radps
    anchor: Anchor


def _pose_from_tf(got: Collected) -> list[tuple[int, float, float, float]]:
    """Return world -> body transforms of the TF topic as poses (odom preferred over map)."""
    for world in k.WORLD_FRAMES:
        rows = [
            (t, x, y, yaw)
            for t, parent, child, x, y, yaw in got.tf
            if parent == world and child in k.BODY_FRAMES
        ]
        if rows:
            got.pose_frame = world
            return rows
    return []


def _kabsch_2d(src: F64, dst: F64) -> tuple[float, float, float]:
    """Return (rotation, dx, dy) of the rigid motion taking points ``src`` (N, 2) onto ``dst``."""
    cs, cd = src.mean(axis=0), dst.mean(axis=0)
    a, b = src - cs, dst - cd
    rot = math.atan2(
        float(np.sum(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])),
        float(np.sum(a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1])),
    )
    c, s = math.cos(rot), math.sin(rot)
    return rot, float(cd[0] - (c * cs[0] - s * cs[1])), float(cd[1] - (s * cs[0] + c * cs[1]))


def _unwrap_interp(t: F64, tp: F64, yaw: F64) -> F64:
    return np.interp(t, tp, np.unwrap(yaw))


def fuse(
    path: str,
    got: Collected,
    origin: tuple[float, float] | None = None,
    drift_window_s: float = DRIFT_WINDOW_S,
) -> Track:
    """Build the run's track from the collected messages (see the module docstring)."""
    pose = sorted(got.pose) or sorted(_pose_from_tf(got))
    gps = sorted(got.gps)
    times = [r[0] for r in (pose[:1] + gps[:1] + got.imu[:1] + got.ranges[:1] + got.images[:1])]
    if not pose and not gps:
        raise EmptyLogError(path, f"no GPS fix and no pose to build a track from; {got.found()}")
    t0 = min(times)
    if origin is None:
        if not gps:
            raise EmptyLogError(
                path,
                "poses but no GPS fix (sensor_msgs/msg/NavSatFix) to place them on the map; "
                f"{got.found()}; give the mission the log belongs to, so its origin is used",
            )
        origin = (gps[0][1], gps[0][2])
    frame = LocalFrame(origin[0], origin[1])
    g = np.asarray(gps, dtype=np.float64).reshape(-1, 4)
    gt = (g[:, 0] - t0) / 1e9
    gx, gy = frame.to_local_array(g[:, 1], g[:, 2])
    gps_arr = np.column_stack([gt, g[:, 1], g[:, 2], gx, gy, g[:, 3]])
    imu = np.asarray(sorted(got.imu), dtype=np.float64).reshape(-1, 3)
    imu[:, 0] = (imu[:, 0] - t0) / 1e9
    if not pose:
        from weed_core.runlog.gps_only import course_over_ground, yaw_at

        ok = np.isfinite(imu[:, 1])
        yaw = yaw_at(gt, imu[ok, 0], imu[ok, 1]) if ok.any() else course_over_ground(gx, gy)
        anchor = Anchor(0.0, 0.0, 0.0, len(gt), 0.0, "gps-only")
        return Track(t0, frame, gt, gx, gy, yaw, gps_arr, imu, anchor)
    p = np.asarray(pose, dtype=np.float64)
    pt = (p[:, 0] - t0) / 1e9
    anchor = _anchor(pt, p[:, 1], p[:, 2], p[:, 3], gt, gx, gy, imu, origin_only=not gps)
    c, s = math.cos(anchor.rotation_rad), math.sin(anchor.rotation_rad)
    x = c * p[:, 1] - s * p[:, 2] + anchor.dx_m
    y = s * p[:, 1] + c * p[:, 2] + anchor.dy_m
    yaw = np.remainder(p[:, 3] + anchor.rotation_rad + math.pi, 2 * math.pi) - math.pi
    if drift_window_s > 0 and len(gt) >= 3:
        x, y, anchor = _correct_drift(pt, x, y, gt, gx, gy, anchor, drift_window_s)
    return Track(t0, frame, pt, x, y, yaw, gps_arr, imu, anchor)


def _correct_drift(
    pt: F64, x: F64, y: F64, gt: F64, gx: F64, gy: F64, anchor: Anchor, window_s: float
) -> tuple[F64, F64, Anchor]:
    """Pull the anchored odometry onto the fixes where it drifted away from them.

    The residual at each fix (fix minus anchored odometry) is averaged over the fixes within
    ``window_s`` (so GPS noise is smoothed, not copied into the track) and interpolated over
    the poses' times; before the first and after the last fix it is held.
    """
    inside = (gt >= pt[0]) & (gt <= pt[-1])
    if inside.sum() < 3:
        return x, y, anchor
    t = gt[inside]
    rx = gx[inside] - np.interp(t, pt, x)
    ry = gy[inside] - np.interp(t, pt, y)
    near = np.abs(t[:, None] - t[None, :]) <= window_s / 2
    sx = (near * rx[None, :]).sum(axis=1) / near.sum(axis=1)
    sy = (near * ry[None, :]).sum(axis=1) / near.sum(axis=1)
    x2, y2 = x + np.interp(pt, t, sx), y + np.interp(pt, t, sy)
    res = np.hypot(gx[inside] - np.interp(t, pt, x2), gy[inside] - np.interp(t, pt, y2))
    rms = float(np.sqrt(np.mean(res**2)))
    return x2, y2, replace(anchor, rms_m=rms, drift_window_s=window_s, rms_rigid_m=anchor.rms_m)


def _anchor(
    pt: F64, px: F64, py: F64, pyaw: F64, gt: F64, gx: F64, gy: F64, imu: F64, origin_only: bool
) -> Anchor:
    """Fit the odometry frame to the fixes (see the module docstring)."""
    if origin_only:  # no fixes: the pose frame is taken as ENU at the given origin
        return Anchor(0.0, 0.0, 0.0, 0, math.nan, "origin")
    inside = (gt >= pt[0]) & (gt <= pt[-1])
    if not inside.any():  # fixes only before or after the odometry: use the nearest one
        inside = np.zeros(len(gt), dtype=bool)
        inside[int(np.argmin(np.minimum(abs(gt - pt[0]), abs(gt - pt[-1]))))] = True
    ox, oy = np.interp(gt[inside], pt, px), np.interp(gt[inside], pt, py)
    src = np.column_stack([ox, oy])
    dst = np.column_stack([gx[inside], gy[inside]])
    spread = float(np.max(np.hypot(*(src - src.mean(axis=0)).T))) if len(src) > 1 else 0.0
    imu_ok = np.isfinite(imu[:, 1]) if len(imu) else np.zeros(0, dtype=bool)
    if imu_ok.any():  # the IMU tells the rotation directly: ENU yaw minus odometry yaw
        yi = _unwrap_interp(imu[imu_ok, 0], pt, pyaw)
        d = imu[imu_ok, 1] - yi
        imu_rot = math.atan2(float(np.mean(np.sin(d))), float(np.mean(np.cos(d))))
    if spread >= MIN_SPREAD_M:
        rot, dx, dy = _kabsch_2d(src, dst)
        how = "gps"
    elif imu_ok.any():
        rot, how = imu_rot, "gps+imu"
        c, s = math.cos(rot), math.sin(rot)
        dx = float(np.mean(dst[:, 0] - (c * src[:, 0] - s * src[:, 1])))
        dy = float(np.mean(dst[:, 1] - (s * src[:, 0] + c * src[:, 1])))
    else:  # no way to know the rotation: keep the odometry's axes
        rot, how = 0.0, "gps-translation"
        dx, dy = (dst - src).mean(axis=0).tolist()
    c, s = math.cos(rot), math.sin(rot)
    res = dst - np.column_stack([c * ox - s * oy + dx, s * ox + c * oy + dy])
    rms = float(np.sqrt(np.mean(np.sum(res**2, axis=1))))
    return Anchor(rot, dx, dy, int(inside.sum()), rms, how)
