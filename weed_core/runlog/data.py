"""RunData: a run as arrays, the form the web app and the 3D replay consume.

A run comes from the simulator (through an MCAP log or a :class:`MemoryRecorder`) or from a
robot's own log, which may hold only GPS fixes and a compass. Arrays are numpy float64 unless
said otherwise; times are seconds since mission start; positions are local ENU metres at
``info.origin_lat/lon``; yaw is radians CCW from east. Missing signals are arrays of NaN with the
right shape (a GPS-only log has no module angles), never absent attributes.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from weed_core.sim.recorder import MemoryRecorder

F64 = npt.NDArray[np.float64]
I64 = npt.NDArray[np.int64]


@dataclass(frozen=True)
class RunInfo:
    """What the log says about itself."""

    origin_lat: float
    origin_lon: float
    source: str  # "weed-simulator", "robot", ...
    seed: int | None = None
    mission: dict[str, Any] | None = None  # native mission JSON, when the log carries it
    robot_config: dict[str, Any] | None = None
    summary: dict[str, Any] | None = None  # the simulate --json object, when present


@dataclass(frozen=True)
class RunData:
    """A run as arrays; every state array has length N, every GPS array length M, and so on.

    Attributes
    ----------
    t_s, x_m, y_m, yaw_rad : (N,) float64
        Truth (simulator) or best available pose (robot log: GPS position, compass yaw).
    est_x_m, est_y_m, est_yaw_rad : (N,) float64
        The robot's own estimate (NaN when the log has none).
    module_angles_rad : (N, 3) float64
        Module angles relative to the body.
    wheel_speeds_mps, driver_temps_c : (N, 6) float64
        Paper numbering v1..v6.
    derate_factor, speed_scale_k, slip_mps : (N,) float64
    route_index : (N,) int64
    gps_t_s, gps_lat, gps_lon, gps_x_m, gps_y_m : (M,) float64
    compass_t_s, compass_yaw_rad : (K,) float64
    sonar_t_s, sonar_range_m : (S,) float64 (NaN range: no echo); sonar_index (S,) int64
    frame_t_s, frame_x_m, frame_y_m, frame_yaw_rad, frame_hfov_rad, frame_range_m : (C,)
    frame_scan_id : list of str | None, length C
    frame_targets : list of tuple of target ids, length C
    events : list of dicts with ``t_s``, ``kind``, ``message``, ``level``, ``data``
    module_target_angles_rad : (N, 3) float64
        The steering targets the modules were driven towards.
    body_vx_mps, body_vy_mps, body_w_radps : (N,) float64
        Body twist in the body frame (+x forward, +y left, CCW).
    mode : list of str, length N
        The executive's mode per state sample ("" when unknown).
    gps_sigma_m : (M,) float64
        The receiver's per-axis standard deviation (NaN when unknown).
    compass_gyro_radps : (K,) float64
    sonar_bearing_rad : (S,) float64
        Sonar bearing in the body frame, CCW from +x.

    The fields after ``events`` were added after the first version of this contract and
    default to empty arrays, so code that builds a RunData without them keeps working.
    """

    info: RunInfo
    t_s: F64
    x_m: F64
    y_m: F64
    yaw_rad: F64
    est_x_m: F64
    est_y_m: F64
    est_yaw_rad: F64
    module_angles_rad: F64
    wheel_speeds_mps: F64
    driver_temps_c: F64
    derate_factor: F64
    speed_scale_k: F64
    slip_mps: F64
    route_index: I64
    gps_t_s: F64
    gps_lat: F64
    gps_lon: F64
    gps_x_m: F64
    gps_y_m: F64
    compass_t_s: F64
    compass_yaw_rad: F64
    sonar_t_s: F64
    sonar_index: I64
    sonar_range_m: F64
    frame_t_s: F64
    frame_x_m: F64
    frame_y_m: F64
    frame_yaw_rad: F64
    frame_hfov_rad: F64
    frame_range_m: F64
    frame_scan_id: list[str | None] = field(default_factory=list)
    frame_targets: list[tuple[str, ...]] = field(default_factory=list)
    events: list[dict[str, Any]] = field(default_factory=list)
    module_target_angles_rad: F64 = field(default_factory=lambda: np.zeros((0, 3)))
    body_vx_mps: F64 = field(default_factory=lambda: np.zeros(0))
    body_vy_mps: F64 = field(default_factory=lambda: np.zeros(0))
    body_w_radps: F64 = field(default_factory=lambda: np.zeros(0))
    mode: list[str] = field(default_factory=list)
    gps_sigma_m: F64 = field(default_factory=lambda: np.zeros(0))
    compass_gyro_radps: F64 = field(default_factory=lambda: np.zeros(0))
    sonar_bearing_rad: F64 = field(default_factory=lambda: np.zeros(0))

    @property
    def duration_s(self) -> float:
        """Time span of the state samples (0 for an empty run)."""
        return float(self.t_s[-1] - self.t_s[0]) if len(self.t_s) else 0.0

    @property
    def speed_mps(self) -> F64:
        """Ground speed from the pose track, m/s (length N; 0 where it cannot be derived)."""
        if len(self.t_s) < 2:
            return np.zeros(len(self.t_s))
        dt = np.diff(self.t_s)
        d = np.hypot(np.diff(self.x_m), np.diff(self.y_m))
        v = np.divide(d, dt, out=np.zeros_like(d), where=dt > 0)
        return np.concatenate([[v[0]], v])


def _arr(values: list[float]) -> F64:
    return np.asarray(values, dtype=np.float64)


def from_memory(rec: MemoryRecorder) -> RunData:
    """Build RunData from a :class:`MemoryRecorder` filled by a run."""
    if rec.header is None:
        raise ValueError("the recorder holds no run (begin was never called)")
    h = rec.header
    s = rec.states
    info = RunInfo(
        origin_lat=h.origin_lat,
        origin_lon=h.origin_lon,
        source=h.source,
        seed=h.seed,
        mission=h.mission,
        robot_config=h.robot_config,
        summary=rec.summary,
    )
    n = len(s)
    return RunData(
        info=info,
        t_s=_arr([q.t_s for q in s]),
        x_m=_arr([q.x_m for q in s]),
        y_m=_arr([q.y_m for q in s]),
        yaw_rad=_arr([q.yaw_rad for q in s]),
        est_x_m=_arr([q.est_x_m for q in s]),
        est_y_m=_arr([q.est_y_m for q in s]),
        est_yaw_rad=_arr([q.est_yaw_rad for q in s]),
        module_angles_rad=np.asarray([q.module_angles_rad for q in s], dtype=np.float64).reshape(
            n, 3
        ),
        wheel_speeds_mps=np.asarray([q.wheel_speeds_mps for q in s], dtype=np.float64).reshape(
            n, 6
        ),
        driver_temps_c=np.asarray([q.driver_temps_c for q in s], dtype=np.float64).reshape(n, 6),
        derate_factor=_arr([q.derate_factor for q in s]),
        speed_scale_k=_arr([q.speed_scale_k for q in s]),
        slip_mps=_arr([q.slip_mps for q in s]),
        route_index=np.asarray([q.route_index for q in s], dtype=np.int64),
        gps_t_s=_arr([f.t_s for f in rec.fixes]),
        gps_lat=_arr([f.lat for f in rec.fixes]),
        gps_lon=_arr([f.lon for f in rec.fixes]),
        gps_x_m=_arr([f.x_m for f in rec.fixes]),
        gps_y_m=_arr([f.y_m for f in rec.fixes]),
        compass_t_s=_arr([c.t_s for c in rec.compasses]),
        compass_yaw_rad=_arr([c.yaw_rad for c in rec.compasses]),
        sonar_t_s=_arr([r.t_s for r in rec.sonars]),
        sonar_index=np.asarray([r.index for r in rec.sonars], dtype=np.int64),
        sonar_range_m=_arr([np.nan if r.range_m is None else r.range_m for r in rec.sonars]),
        frame_t_s=_arr([f.t_s for f in rec.frames]),
        frame_x_m=_arr([f.x_m for f in rec.frames]),
        frame_y_m=_arr([f.y_m for f in rec.frames]),
        frame_yaw_rad=_arr([f.yaw_rad for f in rec.frames]),
        frame_hfov_rad=_arr([f.hfov_rad for f in rec.frames]),
        frame_range_m=_arr([f.range_m for f in rec.frames]),
        frame_scan_id=[f.scan_id for f in rec.frames],
        frame_targets=[f.targets_in_view for f in rec.frames],
        events=[
            {"t_s": e.t_s, "kind": e.kind, "message": e.message, "level": e.level, "data": e.data}
            for e in rec.events
        ],
        module_target_angles_rad=np.asarray(
            [q.module_target_angles_rad for q in s], dtype=np.float64
        ).reshape(n, 3),
        body_vx_mps=_arr([q.vx_mps for q in s]),
        body_vy_mps=_arr([q.vy_mps for q in s]),
        body_w_radps=_arr([q.w_radps for q in s]),
        mode=[q.mode for q in s],
        gps_sigma_m=_arr([f.sigma_m for f in rec.fixes]),
        compass_gyro_radps=_arr([c.gyro_radps for c in rec.compasses]),
        sonar_bearing_rad=_arr([r.bearing_body_rad for r in rec.sonars]),
    )
