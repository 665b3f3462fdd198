"""Protobuf encoding of our topics (``encoding="protobuf"``), packed by hand with ``struct``.

Why by hand: a state sample becomes six messages, ten times a simulated second, and the
simulator must run at 1000x real time. Packing ten doubles with one ``struct`` call costs about
a tenth of formatting them as JSON text, and building protobuf message objects costs more than
both. Every message here is a valid encoding of the schemas in
:mod:`weed_core.runlog.proto_schemas` (the tests decode them with the protobuf library).
Fields equal to zero are still written where that keeps a fixed layout; proto3 allows it.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Callable

from weed_core.runlog import topics as tp
from weed_core.runlog.proto_schemas import file_descriptor_set
from weed_core.runlog.proto_wire import length_delimited as ld
from weed_core.runlog.proto_wire import varint
from weed_core.runlog.rotations import rotations
from weed_core.sim.recorder import CameraFrame, CompassReading, GpsFix, SonarReading, StateSample

_NS = 1_000_000_000
_XY = struct.Struct("<BdBd").pack  # Vector3 x, y  (z = 0 left out)
_POSE = struct.Struct("<BBBdBdBBBdBd").pack  # Pose: position{x,y}, orientation{z,w}
_MODULES = struct.Struct("<BB3dBB3dBB3d").pack
_WHEELS = struct.Struct("<BB6dBdBdBdBd").pack
_DRIVERS = struct.Struct("<BB6dBdBd").pack
_GPS = struct.Struct("<BdBdBdBB9dBB").pack
_COMPASS = struct.Struct("<BdBdBd").pack
_DOUBLE = struct.Struct("<Bd").pack
_CAMERA_TF = b"\x12\x09base_link\x1a\x06camera\x22\x00\x2a\x24" + struct.pack(
    "<BdBdBdBd", 0x09, -0.5, 0x11, 0.5, 0x19, -0.5, 0x21, 0.5
)

Msg = Callable[[int, int, bytes], None]


def _ts(t_ns: int) -> bytes:
    """Return field 1 holding a google.protobuf.Timestamp (most of our messages)."""
    sec, nsec = divmod(t_ns, _NS)
    body = b"\x08" + varint(sec) + b"\x10" + varint(nsec)
    return b"\x0a" + bytes((len(body),)) + body


class ProtoEncoder:
    """Write each sample as protobuf messages on the recorder's channels."""

    schema_encoding = "protobuf"
    message_encoding = "protobuf"

    def __init__(
        self, msg: Msg, channels: dict[str, int], pivots_m: tuple[tuple[float, float], ...]
    ) -> None:
        self._msg = msg
        self._ch = channels
        self._mid = [
            b"\x12\x09base_link\x1a\x08module_%d\x22\x12" % (i + 1)
            + _XY(0x09, px, 0x11, py)
            + b"\x2a\x12"
            for i, (px, py) in enumerate(pivots_m)
        ]

    @staticmethod
    def schema_data(name: str) -> bytes:
        """Return the schema record's data for a schema name."""
        return file_descriptor_set(name)

    def state(self, s: StateSample, t_ns: int) -> None:
        """Write pose, estimate, transforms, modules, wheels and drivers of one state."""
        ch, msg = self._ch, self._msg
        tsf = _ts(t_ns)
        qz, qw, ez, ew, *mods = rotations(s)
        msg(
            ch[tp.POSE],
            t_ns,
            tsf
            + b"\x12\x09local_enu\x1a\x28"
            + _POSE(0x0A, 18, 0x09, s.x_m, 0x11, s.y_m, 0x12, 18, 0x19, qz, 0x21, qw),
        )
        msg(
            ch[tp.POSE_ESTIMATE],
            t_ns,
            tsf
            + b"\x12\x09local_enu\x1a\x28"
            + _POSE(
                0x0A,
                18,
                0x09,
                s.est_x_m,
                0x11,
                s.est_y_m,
                0x12,
                18,
                0x19,
                ez,
                0x21,
                ew,
            ),
        )
        n = len(tsf)
        body = (
            tsf
            + b"\x12\x09local_enu\x1a\x09base_link\x22\x12"
            + _XY(0x09, s.x_m, 0x11, s.y_m)
            + b"\x2a\x12"
            + _XY(0x19, qz, 0x21, qw)
        )
        parts = [b"\x0a" + bytes((len(body),)) + body]
        a = s.module_angles_rad
        for i, mid in enumerate(self._mid):
            part = tsf + mid + _XY(0x19, mods[2 * i], 0x21, mods[2 * i + 1])
            parts.append(b"\x0a" + bytes((len(part),)) + part)
        parts.append(b"\x0a" + bytes((n + len(_CAMERA_TF),)) + tsf + _CAMERA_TF)
        msg(ch[tp.TF], t_ns, b"".join(parts))
        v = s.wheel_speeds_mps
        t = s.module_target_angles_rad
        msg(
            ch[tp.MODULES],
            t_ns,
            tsf
            + _MODULES(
                0x12,
                24,
                a[0],
                a[1],
                a[2],
                0x1A,
                24,
                t[0],
                t[1],
                t[2],
                0x22,
                24,
                0.5 * (v[0] + v[1]),
                0.5 * (v[2] + v[3]),
                0.5 * (v[4] + v[5]),
            ),
        )
        msg(
            ch[tp.WHEELS],
            t_ns,
            tsf
            + _WHEELS(
                0x12, 48, *v, 0x19, s.vx_mps, 0x21, s.vy_mps, 0x29, s.w_radps, 0x31, s.slip_mps
            ),
        )
        msg(
            ch[tp.DRIVERS],
            t_ns,
            tsf
            + _DRIVERS(0x12, 48, *s.driver_temps_c, 0x19, s.derate_factor, 0x21, s.speed_scale_k),
        )

    def status(self, t_ns: int, route_index: int, mode: str) -> None:
        """Write the executive's route and mode."""
        data = _ts(t_ns) + b"\x10" + varint(max(route_index, 0)) + ld(3, mode.encode())
        self._msg(self._ch[tp.STATUS], t_ns, data)

    def gps(self, f: GpsFix, t_ns: int) -> None:
        """Write a LocationFix (timestamp is its field 6) with a diagonal covariance."""
        sec, nsec = divmod(t_ns, _NS)
        body = b"\x08" + varint(sec) + b"\x10" + varint(nsec)
        var = f.sigma_m * f.sigma_m
        data = (
            b"\x32"
            + bytes((len(body),))
            + body
            + b"\x3a\x03gps"
            + _GPS(
                0x09,
                f.lat,
                0x11,
                f.lon,
                0x19,
                0.0,
                0x22,
                72,
                var,
                0,
                0,
                0,
                var,
                0,
                0,
                0,
                4 * var,
                0x28,
                2,
            )
        )
        self._msg(self._ch[tp.GPS], t_ns, data)

    def compass(self, c: CompassReading, t_ns: int) -> None:
        """Write a compass reading."""
        heading = math.degrees(math.pi / 2 - c.yaw_rad) % 360.0
        data = _ts(t_ns) + _COMPASS(0x11, c.yaw_rad, 0x19, heading, 0x21, c.gyro_radps)
        self._msg(self._ch[tp.COMPASS], t_ns, data)

    def sonar(self, r: SonarReading, t_ns: int) -> None:
        """Write a sonar ranging; no range field when nothing echoed."""
        data = (
            _ts(t_ns)
            + b"\x12\x09base_link\x18"
            + varint(r.index)
            + _DOUBLE(0x21, r.bearing_body_rad)
            + (b"" if r.range_m is None else _DOUBLE(0x29, r.range_m))
        )
        self._msg(self._ch[tp.SONAR], t_ns, data)

    def camera(self, f: CameraFrame, t_ns: int) -> None:
        """Write a camera frame."""
        data = (
            _ts(t_ns)
            + b"\x12\x09local_enu"
            + ld(3, _COMPASS(0x09, f.x_m, 0x11, f.y_m, 0x19, f.yaw_rad))
            + _DOUBLE(0x21, f.hfov_rad)
            + _DOUBLE(0x29, f.range_m)
            + (b"" if f.scan_id is None else ld(6, f.scan_id.encode()))
            + b"".join(ld(7, target.encode()) for target in f.targets_in_view)
        )
        self._msg(self._ch[tp.CAMERA], t_ns, data)

    def log(self, t_ns: int, level: int, message: str, name: str) -> None:
        """Write a foxglove.Log."""
        data = (
            _ts(t_ns)
            + b"\x10"
            + varint(max(level, 0))
            + ld(3, message.encode())
            + ld(4, name.encode())
        )
        self._msg(self._ch[tp.EVENTS], t_ns, data)

    def geojson(self, t_ns: int, text: str) -> None:
        """Write a foxglove.GeoJSON."""
        self._msg(self._ch[tp.MISSION_GEOJSON], t_ns, ld(1, text.encode()))
