"""Decoded messages (dicts) -> rows of floats, one message at a time or a chunk's batch at once.

Each topic the reader keeps has a row function (``*_row``: one message, any shape: missing
keys, ``null``, numbers as strings, wrong types, all become NaN as :func:`num` says) and a batch
function (``*_rows``: all of one channel's messages in a chunk, as one flat ``array('d')``). A
batch function handles the regular shape only, every key present and every value a number or
``null``, which it checks once for the whole batch; for anything else it returns None and the
caller uses the row function on each message. Both give the same floats (a test holds them to
that), so the batch functions are only a faster way to the same result.

Pose rows keep the quaternion (x, y, qx, qy, qz, qw); yaw is computed from whole columns
(:func:`yaw_from_quaternions`).
"""

from __future__ import annotations

import math
import struct
from array import array
from collections.abc import Callable
from operator import itemgetter
from typing import Any, TypeAlias

import numpy as np
import numpy.typing as npt

from weed_core.runlog.decode import num, nums

F64 = npt.NDArray[np.float64]
Msg = dict[str, Any]
Floats: TypeAlias = "array[float]"  # subscriptable at run time only from Python 3.12
RowFn = Callable[[Msg], list[float]]
RowsFn: TypeAlias = "Callable[[list[Msg]], Floats | None]"

_NAN = math.nan
_NUMBERS = frozenset({float, int, type(None)})  # what JSON and protobuf give for a number


def _floats(values: list[Any]) -> list[Any] | None:
    """Return ``values`` with None as NaN if all are numbers or None, else None.

    ``bool`` is refused (``num`` makes it NaN, ``array('d')`` would make it 1.0); ints stay ints
    (``array('d')`` converts them exactly as ``float`` does).
    """
    kinds = set(map(type, values))
    if not kinds <= _NUMBERS:
        return None
    if type(None) in kinds:
        return [_NAN if v is None else v for v in values]
    return values


def _array(values: list[Any]) -> Floats | None:
    """Return ``values`` as ``array('d')`` (see :func:`_floats`), or None."""
    v = _floats(values)
    if v is None:
        return None
    out = array("d")
    try:  # struct converts about twice as fast as array("d", v), which parses each item
        out.frombytes(struct.pack(f"{len(v)}d", *v))
    except struct.error:  # an integer beyond float range: the row function decides
        return None
    return out


# --- one message ------------------------------------------------------------------------------


def _dict(value: Any) -> dict[str, Any]:
    return value if isinstance(value, dict) else {}


def pose_row(m: Msg) -> list[float]:
    """Return [x, y, qx, qy, qz, qw] of a PoseInFrame (missing quaternion parts are 0)."""
    pose = m.get("pose")
    if not isinstance(pose, dict):
        return [_NAN] * 6
    p = _dict(pose.get("position"))
    q = _dict(pose.get("orientation"))
    return [
        num(p.get("x")),
        num(p.get("y")),
        *(num(q.get(k, 0.0)) for k in ("x", "y", "z", "w")),
    ]


def modules_row(m: Msg) -> list[float]:
    """Return the three module angles, then the three targets."""
    return nums(m.get("angles_rad"), 3) + nums(m.get("target_angles_rad"), 3)


_WHEEL_KEYS = ("vx_mps", "vy_mps", "w_radps", "slip_mps")
_DRIVER_KEYS = ("derate_factor", "speed_scale_k")
_COMPASS_KEYS = ("yaw_rad", "gyro_radps")
_SONAR_KEYS = ("index", "bearing_body_rad", "range_m")


def wheels_row(m: Msg) -> list[float]:
    """Return the six wheel speeds, then vx, vy, w and slip."""
    return nums(m.get("speeds_mps"), 6) + [num(m.get(k)) for k in _WHEEL_KEYS]


def drivers_row(m: Msg) -> list[float]:
    """Return the six driver temperatures, then the derate factor and k."""
    return nums(m.get("temps_c"), 6) + [num(m.get(k)) for k in _DRIVER_KEYS]


def compass_row(m: Msg) -> list[float]:
    """Return [yaw_rad, gyro_radps]."""
    return [num(m.get(k)) for k in _COMPASS_KEYS]


def sonar_row(m: Msg) -> list[float]:
    """Return [index, bearing_body_rad, range_m]."""
    return [num(m.get(k)) for k in _SONAR_KEYS]


_COV_TYPES = {"UNKNOWN": 0, "APPROXIMATED": 1, "DIAGONAL_KNOWN": 2, "KNOWN": 3}


def fix_row(m: Msg) -> list[float] | None:
    """Return [lat, lon, sigma_m, heading_rad] of a LocationFix (None: no latitude/longitude)."""
    if "latitude" not in m or "longitude" not in m:
        return None
    kind = m.get("position_covariance_type", 0)
    kind_n = _COV_TYPES.get(kind, 0) if isinstance(kind, str) else num(kind)
    cov = m.get("position_covariance")
    sigma = _NAN
    if kind_n > 0 and isinstance(cov, list) and cov:
        var = num(cov[0])
        sigma = math.sqrt(var) if var >= 0 else _NAN
    heading = num(m.get("heading")) if "heading" in m else _NAN
    return [num(m["latitude"]), num(m["longitude"]), sigma, heading]


# --- a batch ------------------------------------------------------------------------------------
# Plain loops: in CPython a loop of dict subscripts and one ``+=`` of a tuple per message is
# cheaper than chains of ``map(itemgetter)``. KeyError/TypeError: a key missing or a value of the
# wrong kind somewhere in the batch, so the row functions decide.

_WHEEL_SCALARS = itemgetter(*_WHEEL_KEYS)
_DRIVER_SCALARS = itemgetter(*_DRIVER_KEYS)
_COMPASS_SCALARS = itemgetter(*_COMPASS_KEYS)
_SONAR_SCALARS = itemgetter(*_SONAR_KEYS)


def pose_rows(ms: list[Msg]) -> Floats | None:
    """Return the pose rows of a batch, flat, or None if one message is irregular."""
    out: list[Any] = []
    try:
        for m in ms:
            pose = m["pose"]
            p, q = pose["position"], pose["orientation"]
            out += (p["x"], p["y"], q["x"], q["y"], q["z"], q["w"])
    except (KeyError, TypeError):
        return None
    return _array(out)


def modules_rows(ms: list[Msg]) -> Floats | None:
    """Return the module rows of a batch, flat, or None if one message is irregular."""
    out: list[Any] = []
    try:
        for m in ms:
            a, t = m["angles_rad"], m["target_angles_rad"]
            if type(a) is not list or type(t) is not list or len(a) != 3 or len(t) != 3:
                return None
            out += a
            out += t
    except (KeyError, TypeError):
        return None
    return _array(out)


def _list_then_scalars(ms: list[Msg], key: str, n: int, scalars: itemgetter[Any]) -> Floats | None:
    out: list[Any] = []
    try:
        for m in ms:
            values = m[key]
            if type(values) is not list or len(values) != n:
                return None
            out += values
            out += scalars(m)
    except (KeyError, TypeError):
        return None
    return _array(out)


def wheels_rows(ms: list[Msg]) -> Floats | None:
    """Return the wheel rows of a batch, flat, or None if one message is irregular."""
    return _list_then_scalars(ms, "speeds_mps", 6, _WHEEL_SCALARS)


def drivers_rows(ms: list[Msg]) -> Floats | None:
    """Return the driver rows of a batch, flat, or None if one message is irregular."""
    return _list_then_scalars(ms, "temps_c", 6, _DRIVER_SCALARS)


def _scalars(ms: list[Msg], scalars: itemgetter[Any]) -> Floats | None:
    out: list[Any] = []
    try:
        for m in ms:
            out += scalars(m)
    except (KeyError, TypeError):
        return None
    return _array(out)


def compass_rows(ms: list[Msg]) -> Floats | None:
    """Return the compass rows of a batch, flat, or None if one message is irregular."""
    return _scalars(ms, _COMPASS_SCALARS)


def sonar_rows(ms: list[Msg]) -> Floats | None:
    """Return the sonar rows of a batch, flat, or None if one message is irregular."""
    return _scalars(ms, _SONAR_SCALARS)


def fix_rows(ms: list[Msg]) -> Floats | None:
    """Return the fix rows of a batch, flat, or None if one message is irregular.

    Regular: latitude and longitude present, an integer covariance type above 0 (ours: 2,
    DIAGONAL_KNOWN) and a non-empty covariance list; ``heading`` may be absent (NaN).
    """
    out: list[Any] = []
    try:
        for m in ms:
            kind, cov = m.get("position_covariance_type", 0), m["position_covariance"]
            if type(kind) is not int or kind <= 0 or type(cov) is not list or not cov:
                return None
            out += (m["latitude"], m["longitude"], cov[0], m.get("heading"))
    except (KeyError, TypeError):
        return None
    values = _array(out)
    if values is None:
        return None
    rows = np.frombuffer(values, dtype=np.float64).reshape(-1, 4)
    var = rows[:, 2].copy()
    rows[:, 2] = np.nan
    ok = var >= 0  # NaN and negative variances give NaN, as math.sqrt is not asked
    rows[ok, 2] = np.sqrt(var[ok])
    return values


def yaw_from_quaternions(q: F64) -> F64:
    """Return yaw (rad, CCW about +z, in (-pi, pi]) of (n, 4) quaternions [x, y, z, w]."""
    qx, qy, qz, qw = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    return np.asarray(
        np.arctan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz)), dtype=np.float64
    )
