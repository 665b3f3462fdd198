"""Our JSON topics decoded straight into typed structs (msgspec), then into rows.

Why: ``json`` builds a dict per object, a str per key and a number per value for every
message, about 60 % of a whole read. msgspec decodes into the few fields the reader keeps
(other keys are skipped, though checked as JSON), checks their types on the way and costs about
a quarter as much. A batch (one channel's messages in a chunk) takes this way when every message
decodes into its topic's struct: valid UTF-8, the keys present, numbers or ``null`` where numbers
belong, lists of the right length. Any other batch returns None and the caller decodes it with
``json`` and the functions of :mod:`weed_core.runlog.rows`, which give the same floats; the
tests compare the two on random message texts. msgspec and ``json`` agree on what they accept:
msgspec refuses what ``json`` takes beyond JSON (``NaN``, ``Infinity``, numbers beyond float
range, lone surrogates), which then goes the ``json`` way, and parses numbers to the same values
(integers stay ints, floats are correctly rounded).
"""

from __future__ import annotations

import math
import struct
from array import array
from collections.abc import Callable
from typing import Any, NamedTuple, TypeAlias

import msgspec

from weed_core.runlog import topics as tp

Floats: TypeAlias = "array[float]"
Num: TypeAlias = int | float | None  # a JSON number or null (a bool is refused, as num() does)

_NAN = math.nan


class _Vector(msgspec.Struct, gc=False):
    x: Num
    y: Num


class _Quaternion(msgspec.Struct, gc=False):
    x: Num
    y: Num
    z: Num
    w: Num


class _Pose(msgspec.Struct, gc=False):
    position: _Vector
    orientation: _Quaternion


class PoseInFrame(msgspec.Struct, gc=False):
    """foxglove.PoseInFrame: the pose (timestamp and frame are not kept)."""

    pose: _Pose


class ModuleStates(msgspec.Struct, gc=False):
    """weed.ModuleStates."""

    angles_rad: list[Num]
    target_angles_rad: list[Num]


class WheelSpeeds(msgspec.Struct, gc=False):
    """weed.WheelSpeeds."""

    speeds_mps: list[Num]
    vx_mps: Num
    vy_mps: Num
    w_radps: Num
    slip_mps: Num


class DriverTemperatures(msgspec.Struct, gc=False):
    """weed.DriverTemperatures."""

    temps_c: list[Num]
    derate_factor: Num
    speed_scale_k: Num


class Compass(msgspec.Struct, gc=False):
    """weed.Compass."""

    yaw_rad: Num
    gyro_radps: Num


class SonarRange(msgspec.Struct, gc=False):
    """weed.SonarRange."""

    index: Num
    bearing_body_rad: Num
    range_m: Num


class LocationFix(msgspec.Struct, gc=False):
    """foxglove.LocationFix (``heading`` may be absent; a missing covariance type is 0)."""

    latitude: Num
    longitude: Num
    position_covariance: list[Num]
    position_covariance_type: int = 0
    heading: Num = None


def _pack(values: list[Any]) -> Floats | None:
    """Return numbers and None (as NaN) as ``array('d')``; None for an int beyond float range."""
    out = array("d")
    try:
        out.frombytes(struct.pack(f"{len(values)}d", *values))
    except struct.error:  # a null, or an integer too large for a float
        if None not in values:
            return None
        values = [_NAN if v is None else v for v in values]
        try:
            out.frombytes(struct.pack(f"{len(values)}d", *values))
        except struct.error:
            return None
    return out


def _pose_rows(ms: list[PoseInFrame]) -> Floats | None:
    out: list[Any] = []
    for m in ms:
        p = m.pose
        a, q = p.position, p.orientation
        out += (a.x, a.y, q.x, q.y, q.z, q.w)
    return _pack(out)


def _module_rows(ms: list[ModuleStates]) -> Floats | None:
    out: list[Any] = []
    for m in ms:
        a, t = m.angles_rad, m.target_angles_rad
        if len(a) != 3 or len(t) != 3:
            return None
        out += a
        out += t
    return _pack(out)


def _wheel_rows(ms: list[WheelSpeeds]) -> Floats | None:
    out: list[Any] = []
    for m in ms:
        v = m.speeds_mps
        if len(v) != 6:
            return None
        out += v
        out += (m.vx_mps, m.vy_mps, m.w_radps, m.slip_mps)
    return _pack(out)


def _driver_rows(ms: list[DriverTemperatures]) -> Floats | None:
    out: list[Any] = []
    for m in ms:
        v = m.temps_c
        if len(v) != 6:
            return None
        out += v
        out += (m.derate_factor, m.speed_scale_k)
    return _pack(out)


def _compass_rows(ms: list[Compass]) -> Floats | None:
    out: list[Any] = []
    for m in ms:
        out += (m.yaw_rad, m.gyro_radps)
    return _pack(out)


def _sonar_rows(ms: list[SonarRange]) -> Floats | None:
    out: list[Any] = []
    for m in ms:
        out += (m.index, m.bearing_body_rad, m.range_m)
    return _pack(out)


def _fix_rows(ms: list[LocationFix]) -> Floats | None:
    """Rows [lat, lon, sigma, heading]; sigma as rows.fix_row computes it (kind > 0 only)."""
    out: list[Any] = []
    for m in ms:
        cov = m.position_covariance
        if m.position_covariance_type <= 0 or not cov:
            return None
        out += (m.latitude, m.longitude, cov[0], m.heading)
    values = _pack(out)
    if values is None:
        return None
    for i in range(2, len(values), 4):
        var = values[i]
        values[i] = math.sqrt(var) if var >= 0 else _NAN
    return values


class Typed(NamedTuple):
    """A topic's struct decoder and the function from its structs to flat rows."""

    decoder: msgspec.json.Decoder[Any]
    rows: Callable[[list[Any]], Floats | None]


def _typed(kind: type, rows: Callable[[list[Any]], Floats | None]) -> Typed:
    return Typed(msgspec.json.Decoder(kind), rows)


TOPICS: dict[str, Typed] = {
    tp.POSE: _typed(PoseInFrame, _pose_rows),
    tp.POSE_ESTIMATE: _typed(PoseInFrame, _pose_rows),
    tp.MODULES: _typed(ModuleStates, _module_rows),
    tp.WHEELS: _typed(WheelSpeeds, _wheel_rows),
    tp.DRIVERS: _typed(DriverTemperatures, _driver_rows),
    tp.COMPASS: _typed(Compass, _compass_rows),
    tp.SONAR: _typed(SonarRange, _sonar_rows),
}
FIX = _typed(LocationFix, _fix_rows)


def rows(typed: Typed, payloads: list[bytes]) -> Floats | None:
    """Return the rows of a batch of JSON messages, or None when one does not fit the struct."""
    try:
        # UTF-8 as json requires (msgspec checks only the strings it keeps); joined with an
        # ASCII newline, which ends any multi-byte sequence, so each message is checked alone
        b"\n".join(payloads).decode()
        ms = list(map(typed.decoder.decode, payloads))
    except (UnicodeDecodeError, msgspec.MsgspecError):
        return None
    return typed.rows(ms)
