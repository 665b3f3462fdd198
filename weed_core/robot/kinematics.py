"""Kinematics of the three-module robot: body twist <-> module targets <-> six wheel speeds.

Conventions (DESIGN.md): body frame x forward (towards module 1), y left; angles and yaw rates
counter-clockwise positive. A module's angle ``phi`` is measured from body +x, within
``-limit..+limit`` (+-90 deg). Its wheels are numbered as in the paper: ``v[2i]`` is the left
wheel (paper ``v_{2i-1}``) and ``v[2i+1]`` the right wheel (paper ``v_{2i}``) of module ``i``
(0-based here). The paper draws Z down (clockwise positive); its eq. 1 ``(v1 - v2)/D`` is our
``(v_R - v_L)/D`` with the sign flipped to CCW.

One general form holds every mode of the paper: the pivot velocity of module ``i`` at ``p_i`` is
``u_i = (vx - w*p_iy, vy + w*p_ix)``; its direction is the target angle and its length the module
speed ``s_i``. The module's yaw rate in the world is ``w + phi_dot_i`` (body rate plus steering
rate), so its wheels run at ``v_L,R = s_i -/+ (D/2)(w + phi_dot_i)``.

Pure functions over plain floats and tuples: on three modules numpy's per-call overhead costs
tens of microseconds where plain arithmetic costs a few (``bench/bench_control_step.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Final, NamedTuple

from weed_core.robot.config import RobotConfig

Float3 = tuple[float, float, float]
Float6 = tuple[float, float, float, float, float, float]
Bool3 = tuple[bool, bool, bool]
Float4 = tuple[float, float, float, float]
# Final: compiled, a constant or a C static; a plain module name is a dict lookup per use.
_PI: Final = math.pi
_ZERO_SPEED_MPS: Final = 1e-9  # below this a module keeps its angle (WPILib: do not snap to 0 deg)
# math.atan2 and math.hypot have no mypyc primitive: held in a static, a call skips the lookup
# of the function in the math module (about a third of the call's cost).
_atan2: Final = math.atan2
_hypot: Final = math.hypot


def _inverse3(m: list[list[float]]) -> tuple[Float3, Float3, Float3]:
    """Invert a 3x3 matrix by cofactors (the normal matrices here are symmetric positive)."""
    a, b, c = m[0]
    d, e, f = m[1]
    g, h, i = m[2]
    co = (
        (e * i - f * h, -(b * i - c * h), b * f - c * e),
        (-(d * i - f * g), a * i - c * g, -(a * f - c * d)),
        (d * h - e * g, -(a * h - b * g), a * e - b * d),
    )
    det = a * co[0][0] + b * co[1][0] + c * co[2][0]
    if abs(det) < 1e-15:
        raise ValueError("module pivots are collinear: the body twist is not observable")
    r = 1.0 / det
    return (
        (co[0][0] * r, co[0][1] * r, co[0][2] * r),
        (co[1][0] * r, co[1][1] * r, co[1][2] * r),
        (co[2][0] * r, co[2][1] * r, co[2][2] * r),
    )


@dataclass(frozen=True, slots=True)
class DriveGeometry:
    """The numbers the kinematics need, taken once from a :class:`RobotConfig`.

    Attributes
    ----------
    pivots_x_m, pivots_y_m : (3,) floats
        Module pivots in the body frame, metres (module 1 forward, 2 at +120, 3 at -120 deg).
    half_track_m : float
        Half the wheel spacing inside a module, ``D_mod / 2``, metres.
    angle_limit_rad : float
        Module angle range is ``+-angle_limit_rad`` relative to the body.
    flip_hysteresis_rad : float
        How far past the limit a target may go before the module flips 180 deg.
    max_wheel_speed_mps : float
        Wheel surface speed limit, m/s.
    fk_inverses : 8 inverse normal matrices
        Forward kinematics is a least-squares fit whose normal matrix depends only on which
        modules contribute a yaw-rate row (locked or with a known steering rate); index by the
        bit mask of those modules.
    fk_rolling_inverse : inverse normal matrix
        ``fk_inverses[0]`` (no yaw-rate rows), the plant's every step.
    """

    pivots_x_m: Float3
    pivots_y_m: Float3
    half_track_m: float
    angle_limit_rad: float
    flip_hysteresis_rad: float
    max_wheel_speed_mps: float
    fk_inverses: tuple[tuple[Float3, Float3, Float3], ...]
    fk_rolling_inverse: tuple[Float3, Float3, Float3]  # fk_inverses[0], typed: no boxing

    @classmethod
    def from_config(cls, config: RobotConfig) -> DriveGeometry:
        """Take the drive numbers from a robot configuration."""
        px = tuple(p[0] for p in config.module_pivots_m)
        py = tuple(p[1] for p in config.module_pivots_m)
        h = config.module_track_m / 2.0
        inverses = []
        for mask in range(8):
            # Rolling + lateral rows of module i: [1, 0, -py], [0, 1, px] after rotating by the
            # module angle, which leaves E^T E unchanged: the normal matrix is angle-free.
            n = [[0.0] * 3 for _ in range(3)]
            for i in range(3):
                rows = [(1.0, 0.0, -py[i]), (0.0, 1.0, px[i])]
                if mask >> i & 1:
                    rows.append((0.0, 0.0, h))  # yaw-rate row, weighted to a wheel speed
                for r in rows:
                    for a in range(3):
                        for b in range(3):
                            n[a][b] += r[a] * r[b]
            inverses.append(_inverse3(n))
        return cls(
            pivots_x_m=(px[0], px[1], px[2]),
            pivots_y_m=(py[0], py[1], py[2]),
            half_track_m=h,
            angle_limit_rad=config.module_angle_limit_rad,
            flip_hysteresis_rad=config.steering.flip_hysteresis_rad,
            max_wheel_speed_mps=config.max_wheel_speed_mps,
            fk_inverses=tuple(inverses),
            fk_rolling_inverse=inverses[0],
        )


_GEOMETRY_CACHE: dict[int, tuple[RobotConfig, DriveGeometry]] = {}


def geometry_of(config: RobotConfig | DriveGeometry) -> DriveGeometry:
    """Return the drive geometry of a configuration (cached per config object)."""
    if isinstance(config, DriveGeometry):
        return config
    hit = _GEOMETRY_CACHE.get(id(config))
    if hit is not None and hit[0] is config:
        return hit[1]
    if len(_GEOMETRY_CACHE) > 64:
        _GEOMETRY_CACHE.clear()
    geometry = DriveGeometry.from_config(config)
    _GEOMETRY_CACHE[id(config)] = (config, geometry)  # keeping config alive keeps its id unique
    return geometry


class ModuleTargets(NamedTuple):
    """Per-module steering targets for one body twist.

    ``angles_rad`` are within ``+-limit`` (body frame, CCW); ``speeds_mps`` are signed along the
    target angle (negative when the module is flipped and drives backwards); ``flipped`` is True
    where the target is the pivot velocity's direction turned by 180 deg.
    """

    angles_rad: Float3
    speeds_mps: Float3
    flipped: Bool3


class BodyTwist(NamedTuple):
    """A body twist from forward kinematics: m/s in the body frame, rad/s CCW, slip in m/s.

    ``slip_mps`` is the root-mean-square, over the three modules, of the mismatch between the
    fitted pivot velocities and what the wheels say (plus the yaw-rate rows when used): zero
    when the wheels agree with one rigid motion.
    """

    vx_mps: float
    vy_mps: float
    w_radps: float
    slip_mps: float


def pivot_velocities(geometry: DriveGeometry, vx: float, vy: float, w: float) -> Float6:
    """Return ``(ux1, uy1, ux2, uy2, ux3, uy3)``: each pivot's velocity for a body twist."""
    px, py = geometry.pivots_x_m, geometry.pivots_y_m
    return (
        vx - w * py[0],
        vy + w * px[0],
        vx - w * py[1],
        vy + w * px[1],
        vx - w * py[2],
        vy + w * px[2],
    )


def body_from_world(
    vx_world_mps: float, vy_world_mps: float, yaw_rad: float
) -> tuple[float, float]:
    """Rotate a world-frame (ENU) velocity into the body frame of a body at ``yaw_rad``."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return c * vx_world_mps + s * vy_world_mps, -s * vx_world_mps + c * vy_world_mps


def choose_angle(
    direction_rad: float, current_rad: float | None, limit_rad: float, hysteresis_rad: float
) -> tuple[float, bool]:
    """Pick the module angle for a pivot-velocity direction; return (angle, flipped).

    The two representations are ``direction`` (drive forwards) and ``direction -+ 180 deg``
    (drive backwards). With a current potentiometer reading, see :func:`choose_angle_near`;
    without one, take the one within the limit (forwards on a tie), clamped to ``+-limit``.
    """
    if current_rad is not None:
        return choose_angle_near(direction_rad, current_rad, limit_rad, hysteresis_rad)
    a = direction_rad
    angle, flipped = (a, False) if abs(a) <= limit_rad else (a - _PI if a > 0.0 else a + _PI, True)
    lim = limit_rad
    return (lim if angle > lim else (-lim if angle < -lim else angle)), flipped


def choose_angle_near(
    direction_rad: float, current_rad: float, limit_rad: float, hysteresis_rad: float
) -> tuple[float, bool]:
    """Pick the representation nearer the reading; return (angle, flipped), within +-limit.

    It is kept unless past ``limit + hysteresis``, so a command dithering across +-90 deg does
    not make the module sweep 180 deg back and forth. The reading is a plain float (no boxing).
    """
    a = direction_rad
    b = a - _PI if a > 0.0 else a + _PI
    angle, flipped = (a, False) if abs(a - current_rad) <= abs(b - current_rad) else (b, True)
    if abs(angle) > limit_rad + hysteresis_rad:
        angle, flipped = (b, True) if not flipped else (a, False)
    lim = limit_rad
    return (lim if angle > lim else (-lim if angle < -lim else angle)), flipped


def module_targets(
    config: RobotConfig | DriveGeometry,
    vx_mps: float,
    vy_mps: float,
    w_radps: float,
    current_angles_rad: Float3 | None = None,
) -> ModuleTargets:
    """Return each module's target angle, signed speed and flip for a body-frame twist.

    ``current_angles_rad`` are the potentiometer readings: they decide the flip (with
    hysteresis) and are kept as the target when a module's pivot is not moving.
    """
    g = geometry_of(config)
    u = pivot_velocities(g, vx_mps, vy_mps, w_radps)
    lim, hys = g.angle_limit_rad, g.flip_hysteresis_rad
    angles = [0.0, 0.0, 0.0]
    speeds = [0.0, 0.0, 0.0]
    flips = [False, False, False]
    for i in range(3):
        ux, uy = u[2 * i], u[2 * i + 1]
        s = math.hypot(ux, uy)
        cur = None if current_angles_rad is None else current_angles_rad[i]
        if s < _ZERO_SPEED_MPS:
            angles[i] = 0.0 if cur is None else cur
            continue
        angle, flipped = choose_angle(math.atan2(uy, ux), cur, lim, hys)
        angles[i] = angle
        flips[i] = flipped
        # Signed speed along the (possibly clamped) target axis: the projection of u on it.
        speeds[i] = ux * math.cos(angle) + uy * math.sin(angle)
    return ModuleTargets(
        (angles[0], angles[1], angles[2]),
        (speeds[0], speeds[1], speeds[2]),
        (flips[0], flips[1], flips[2]),
    )


def module_command(
    ux: float, uy: float, measured_rad: float, limit_rad: float, hysteresis_rad: float
) -> tuple[float, bool, float, float]:
    """Return one module's (target angle, flipped, drive speed, target speed) for the control.

    ``(ux, uy)`` is the commanded pivot velocity (body frame, m/s), ``measured_rad`` the
    potentiometer angle. Angle, flip and target speed are :func:`module_targets`' for this
    module; the drive speed is the pivot velocity along the *measured* axis, what the wheels
    push while the module is still turning.
    """
    # hypot >= (|ux| + |uy|) / 2: math.hypot (a Python call when compiled) only near rest.
    if abs(ux) + abs(uy) < 4.0 * _ZERO_SPEED_MPS and _hypot(ux, uy) < _ZERO_SPEED_MPS:
        return measured_rad, False, 0.0, 0.0
    angle, flipped = choose_angle_near(_atan2(uy, ux), measured_rad, limit_rad, hysteresis_rad)
    drive = ux * math.cos(measured_rad) + uy * math.sin(measured_rad)
    return angle, flipped, drive, ux * math.cos(angle) + uy * math.sin(angle)


def wheel_speeds(
    config: RobotConfig | DriveGeometry,
    module_speeds_mps: Float3,
    w_radps: float,
    steer_rates_radps: Float3 = (0.0, 0.0, 0.0),
) -> Float6:
    """Return v1..v6 (left, right per module): ``s_i -/+ (D/2)(w + steer_rate_i)``.

    ``steer_rates_radps`` are the modules' rates relative to the body, CCW: the steering
    component that the paper adds to the drive component of each wheel.
    """
    h = geometry_of(config).half_track_m
    s, r = module_speeds_mps, steer_rates_radps
    d0, d1, d2 = h * (w_radps + r[0]), h * (w_radps + r[1]), h * (w_radps + r[2])
    return (s[0] - d0, s[0] + d0, s[1] - d1, s[1] + d1, s[2] - d2, s[2] + d2)


def desaturate(wheel_speeds_mps: Float6, max_speed_mps: float) -> tuple[Float6, float]:
    """Scale all six wheel speeds by one factor ``k <= 1`` so none exceeds ``max_speed_mps``.

    One common factor keeps every speed ratio, hence the ICR and the module steering rates'
    proportions (the paper's scaling factor k). Returns the scaled speeds and k.
    """
    v = wheel_speeds_mps
    m, n = max_speed_mps, -max_speed_mps
    v0, v1, v2, v3, v4, v5 = v
    # Range tests first, no calls: this runs every control step and rarely saturates.
    if (
        n <= v0 <= m
        and n <= v1 <= m
        and n <= v2 <= m
        and n <= v3 <= m
        and n <= v4 <= m
        and n <= v5 <= m
    ):
        return wheel_speeds_mps, 1.0
    peak = max(abs(v0), abs(v1), abs(v2), abs(v3), abs(v4), abs(v5))
    if peak <= max_speed_mps:
        return wheel_speeds_mps, 1.0
    k = max_speed_mps / peak if max_speed_mps > 0.0 else 0.0
    return (v[0] * k, v[1] * k, v[2] * k, v[3] * k, v[4] * k, v[5] * k), k


def forward_kinematics(
    config: RobotConfig | DriveGeometry,
    wheel_speeds_mps: Float6,
    module_angles_rad: Float3,
    steer_rates_radps: Float3 | None = None,
    yaw_rows: Bool3 | None = None,
) -> BodyTwist:
    """Fit the body twist to six wheel speeds and three module angles (least squares).

    Each module contributes its rolling speed ``(v_L + v_R)/2`` along its axis and zero
    velocity across it. With ``steer_rates_radps`` (the modules' rates relative to the body) each
    module also says ``w = (v_R - v_L)/D - steer_rate``, as a row weighted by ``D/2`` so it is
    in m/s like the others; ``yaw_rows`` selects which modules give that row (default: all
    when steer rates are given, none otherwise). The residual is reported as slip.
    """
    g = geometry_of(config)
    v = wheel_speeds_mps
    if yaw_rows is None and steer_rates_radps is None:
        return fit_rolling_only(g, v, module_angles_rad)
    h = g.half_track_m
    px, py = g.pivots_x_m, g.pivots_y_m
    if yaw_rows is None:
        yaw_rows = (True, True, True)
    rates = steer_rates_radps if steer_rates_radps is not None else (0.0, 0.0, 0.0)
    mask = (1 if yaw_rows[0] else 0) | (2 if yaw_rows[1] else 0) | (4 if yaw_rows[2] else 0)
    # b_i: what module i measures as its pivot velocity (along its axis, nothing across).
    bx = [0.0, 0.0, 0.0]
    by = [0.0, 0.0, 0.0]
    yaw = [0.0, 0.0, 0.0]
    r0 = r1 = r2 = 0.0
    for i in range(3):
        s = 0.5 * (v[2 * i] + v[2 * i + 1])
        c, sn = math.cos(module_angles_rad[i]), math.sin(module_angles_rad[i])
        bx[i], by[i] = s * c, s * sn
        r0 += bx[i]
        r1 += by[i]
        r2 += -py[i] * bx[i] + px[i] * by[i]
        if mask >> i & 1:
            # h * w = h * ((vR - vL)/D - rate) = (vR - vL)/2 - h * rate
            yaw[i] = 0.5 * (v[2 * i + 1] - v[2 * i]) - h * rates[i]
            r2 += h * yaw[i]
    inv = g.fk_inverses[mask]
    vx = inv[0][0] * r0 + inv[0][1] * r1 + inv[0][2] * r2
    vy = inv[1][0] * r0 + inv[1][1] * r1 + inv[1][2] * r2
    w = inv[2][0] * r0 + inv[2][1] * r1 + inv[2][2] * r2
    sq = 0.0
    for i in range(3):
        ex = vx - w * py[i] - bx[i]
        ey = vy + w * px[i] - by[i]
        sq += ex * ex + ey * ey
        if mask >> i & 1:
            ez = h * w - yaw[i]
            sq += ez * ez
    return BodyTwist(vx, vy, w, math.sqrt(sq / 3.0))


_new_twist = tuple.__new__


def fit_rolling_only(g: DriveGeometry, v: Float6, angles_rad: Float3) -> BodyTwist:
    """Fit the body twist without yaw-rate rows: :func:`forward_kinematics`'s usual case."""
    # tuple.__new__ skips the NamedTuple's Python-level __new__.
    return _new_twist(BodyTwist, fit_rolling(g, v, angles_rad))


def fit_rolling(g: DriveGeometry, v: Float6, angles_rad: Float3) -> Float4:
    """Return :func:`fit_rolling_only`'s (vx, vy, w, slip) as a plain tuple (the plant's step).

    The same arithmetic in the same order as the general loop (so the same bits), unrolled:
    the plant calls this every control step and the loop's indexing was half its cost. A plain
    tuple of floats is a C struct when compiled; the NamedTuple boxes each float.
    """
    px0, px1, px2 = g.pivots_x_m
    py0, py1, py2 = g.pivots_y_m
    s0 = 0.5 * (v[0] + v[1])
    s1 = 0.5 * (v[2] + v[3])
    s2 = 0.5 * (v[4] + v[5])
    a0, a1, a2 = angles_rad
    bx0, by0 = s0 * math.cos(a0), s0 * math.sin(a0)
    bx1, by1 = s1 * math.cos(a1), s1 * math.sin(a1)
    bx2, by2 = s2 * math.cos(a2), s2 * math.sin(a2)
    # Starting the sums at 0.0 as the loop does keeps the sign of a zero twist at rest.
    r0 = 0.0 + bx0 + bx1 + bx2
    r1 = 0.0 + by0 + by1 + by2
    r2 = 0.0 + (-py0 * bx0 + px0 * by0) + (-py1 * bx1 + px1 * by1) + (-py2 * bx2 + px2 * by2)
    (i00, i01, i02), (i10, i11, i12), (i20, i21, i22) = g.fk_rolling_inverse
    vx = i00 * r0 + i01 * r1 + i02 * r2
    vy = i10 * r0 + i11 * r1 + i12 * r2
    w = i20 * r0 + i21 * r1 + i22 * r2
    ex0, ey0 = vx - w * py0 - bx0, vy + w * px0 - by0
    ex1, ey1 = vx - w * py1 - bx1, vy + w * px1 - by1
    ex2, ey2 = vx - w * py2 - bx2, vy + w * px2 - by2
    sq = 0.0 + (ex0 * ex0 + ey0 * ey0) + (ex1 * ex1 + ey1 * ey1) + (ex2 * ex2 + ey2 * ey2)
    return vx, vy, w, math.sqrt(sq / 3.0)
