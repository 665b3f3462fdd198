"""JSON encoding of our topics: readable, and checked by JSON Schema.

Messages are formatted from fixed ``%`` templates rather than ``json.dumps`` (about 1 us against
6 us a message). Precision: positions 0.1 mm, quaternions 1e-7, other angles 1e-6 rad, speeds
1e-5 m/s, temperatures 1e-3 deg C, latitude/longitude 1e-10 deg. NaN and inf become ``null``
(JSON has neither). The only encoding we write: with that fixed precision a log compresses to
about four fifths of a protobuf one of full doubles and reads 2.5 times faster (msgspec), for
the same write cost (``bench/bench_runlog.py --finale``; figures in ``docs/runlog.md``).
"""

from __future__ import annotations

import json
import math
import re
from typing import Any

from weed_core.runlog import topics as tp
from weed_core.runlog.mcap_write import ChunkedWriter
from weed_core.runlog.schemas import ALL as SCHEMAS
from weed_core.sim.recorder import CameraFrame, CompassReading, GpsFix, SonarReading, StateSample

_NS = 1_000_000_000
# The slow state topics (estimate, /tf, wheels, drivers) are written on a state at least this
# long after the last one that had them: 5 Hz of the simulator's 10 Hz states. The slack keeps
# "every other state" when state times are rounded; a faster caller gets about 5-7 Hz.
SLOW_PERIOD_NS = tp.SLOW_STATE_PERIOD_NS - 50_000_000
_TIME = b'{"sec":%d,"nsec":%d}'
_POSE = (
    b'{"timestamp":%b,"frame_id":"local_enu","pose":{"position":{"x":%.4f,"y":%.4f,"z":0},'
    b'"orientation":{"x":0,"y":0,"z":%.7f,"w":%.7f}}}'
)
_TF_BODY = (
    b'{"transforms":[{"timestamp":%b,"parent_frame_id":"local_enu","child_frame_id":"base_link",'
    b'"translation":{"x":%.4f,"y":%.4f,"z":0},"rotation":{"x":0,"y":0,"z":%.7f,"w":%.7f}}'
)
_TF_MODULE = (
    b',{"timestamp":%%b,"parent_frame_id":"base_link","child_frame_id":"module_%d",'
    b'"translation":{"x":%.5f,"y":%.5f,"z":0},"rotation":{"x":0,"y":0,"z":%%.7f,"w":%%.7f}}'
)
# body (x forward, y left, z up) -> optical (x right, y down, z forward)
_TF_CAMERA = (
    b',{"timestamp":%b,"parent_frame_id":"base_link","child_frame_id":"camera",'
    b'"translation":{"x":0,"y":0,"z":0},"rotation":{"x":-0.5,"y":0.5,"z":-0.5,"w":0.5}}]}'
)
_MODULES = (
    b'{"timestamp":%b,"angles_rad":[%.6f,%.6f,%.6f],"target_angles_rad":[%.6f,%.6f,%.6f],'
    b'"speeds_mps":[%.5f,%.5f,%.5f]}'
)
_WHEELS = (
    b'{"timestamp":%b,"speeds_mps":[%.5f,%.5f,%.5f,%.5f,%.5f,%.5f],'
    b'"vx_mps":%.5f,"vy_mps":%.5f,"w_radps":%.6f,"slip_mps":%.5f}'
)
_DRIVERS = (
    b'{"timestamp":%b,"temps_c":[%.3f,%.3f,%.3f,%.3f,%.3f,%.3f],'
    b'"derate_factor":%.5f,"speed_scale_k":%.5f}'
)
_GPS = (
    b'{"timestamp":%b,"frame_id":"gps","latitude":%.10f,"longitude":%.10f,"altitude":0,'
    b'"position_covariance":[%.5f,0,0,0,%.5f,0,0,0,%.5f],"position_covariance_type":2}'
)
_COMPASS = b'{"timestamp":%b,"yaw_rad":%.6f,"heading_deg":%.5f,"gyro_radps":%.6f}'
_SONAR = b'{"timestamp":%b,"frame_id":"base_link","index":%d,"bearing_body_rad":%.6f,"range_m":%b}'
_CAMERA = (
    b'{"timestamp":%b,"frame_id":"local_enu","pose":{"x_m":%.4f,"y_m":%.4f,"yaw_rad":%.6f},'
    b'"hfov_rad":%.6f,"range_m":%.4f,"scan_id":%b,"targets":%b}'
)
_NONFINITE = re.compile(rb"-?\b(?:nan|inf)\b")


def half(angle_rad: float) -> tuple[float, float]:
    """Return (z, w) of the quaternion of a rotation by ``angle_rad`` about +z.

    An infinite angle (which ``math.sin`` refuses) gives NaN components, so a broken sample is
    still logged rather than stopping the run.
    """
    if math.isinf(angle_rad):
        return math.nan, math.nan
    h = 0.5 * angle_rad
    return math.sin(h), math.cos(h)


def _finite(data: bytes) -> bytes:
    """Replace the ``nan``/``inf`` that ``%f`` prints by JSON ``null`` (no key of ours has them)."""
    if b"nan" in data or b"inf" in data:
        return _NONFINITE.sub(b"null", data)
    return data


def _json_safe(value: Any) -> Any:
    """Return ``value`` with non-finite floats replaced by None, for ``json.dumps``."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_safe(v) for v in value]
    return value


def dumps(value: Any) -> str:
    """Dump compact JSON without NaN (the JSON we embed: mission, config, summary, event data)."""
    return json.dumps(_json_safe(value), separators=(",", ":"), allow_nan=False, default=str)


SCHEMA_ENCODING = "jsonschema"
MESSAGE_ENCODING = "json"


def schema_data(name: str) -> bytes:
    """Return the schema record's data for a schema name."""
    return json.dumps(SCHEMAS[name]).encode()


def _time_obj(t_ns: int) -> dict[str, int]:
    sec, nsec = divmod(t_ns, _NS)
    return {"sec": sec, "nsec": nsec}


class JsonEncoder:
    """Write each sample as JSON messages on the recorder's channels.

    Non-finite values are rare (a broken sample), so instead of scanning every message for the
    ``nan``/``inf`` that ``%f`` prints, the floats of a message are summed: the sum is finite
    whenever they all are, and only a non-finite sum (or an overflow) sends the text through
    :func:`_finite`.
    """

    def __init__(
        self,
        writer: ChunkedWriter,
        channels: dict[str, int],
        pivots_m: tuple[tuple[float, float], ...],
    ) -> None:
        self._w = writer
        self._ch = channels
        self._pose = channels[tp.POSE]
        self._pose_est = channels[tp.POSE_ESTIMATE]
        self._tf = channels[tp.TF]
        self._modules = channels[tp.MODULES]
        self._wheels = channels[tp.WHEELS]
        self._drivers = channels[tp.DRIVERS]
        self._gps = channels[tp.GPS]
        self._compass = channels[tp.COMPASS]
        self._sonar = channels[tp.SONAR]
        self._next_slow_ns = -(2**62)
        self._status_route = -1
        self._status_mode = ""
        self._status_chunk = -1
        self._tf_modules = b"".join(
            _TF_MODULE % (i + 1, px, py) for i, (px, py) in enumerate(pivots_m)
        )

    def _put(self, channel: int, t_ns: int, data: bytes, check: float) -> None:
        """Write one message; ``check`` is the sum of its floats (non-finite: fix the text)."""
        if check - check != 0.0:  # NaN or inf somewhere (inf - inf and nan - nan are NaN)
            data = _finite(data)
        self._w.message(channel, t_ns, data)

    def state(self, s: StateSample) -> None:
        """Write one state: pose and modules; every 0.2 s also estimate, transforms, wheels and
        drivers (``docs/runlog.md`` has the rates); the route and mode when they change, and
        again in every chunk, so that a time-window read finds the value nearby."""
        t_ns = round(s.t_s * _NS)
        slow = t_ns >= self._next_slow_ns
        if slow:
            self._next_slow_ns = t_ns + SLOW_PERIOD_NS
        self._state(s, t_ns, slow)
        chunk = self._w.chunks_closed
        route, mode = s.route_index, s.mode
        if route != self._status_route or mode != self._status_mode or chunk != self._status_chunk:
            self._status_route, self._status_mode, self._status_chunk = route, mode, chunk
            self.status(t_ns, route, mode)

    def _state(self, s: StateSample, t_ns: int, slow: bool) -> None:
        sec, nsec = divmod(t_ns, _NS)
        ts = _TIME % (sec, nsec)
        x, y = s.x_m, s.y_m
        qz, qw = half(s.yaw_rad)
        self._put(self._pose, t_ns, _POSE % (ts, x, y, qz, qw), x + y + qz + qw)
        a1, a2, a3 = s.module_angles_rad
        t1, t2, t3 = s.module_target_angles_rad
        v1, v2, v3, v4, v5, v6 = s.wheel_speeds_mps
        m1, m2, m3 = 0.5 * (v1 + v2), 0.5 * (v3 + v4), 0.5 * (v5 + v6)
        data = _MODULES % (ts, a1, a2, a3, t1, t2, t3, m1, m2, m3)
        self._put(self._modules, t_ns, data, a1 + a2 + a3 + t1 + t2 + t3 + m1 + m2 + m3)
        if not slow:
            return
        ex, ey = s.est_x_m, s.est_y_m
        ez, ew = half(s.est_yaw_rad)
        self._put(self._pose_est, t_ns, _POSE % (ts, ex, ey, ez, ew), ex + ey + ez + ew)
        m1z, m1w = half(a1)
        m2z, m2w = half(a2)
        m3z, m3w = half(a3)
        tf = (
            (_TF_BODY % (ts, x, y, qz, qw))
            + (self._tf_modules % (ts, m1z, m1w, ts, m2z, m2w, ts, m3z, m3w))
            + (_TF_CAMERA % ts)
        )
        self._put(self._tf, t_ns, tf, x + y + qz + qw + m1z + m1w + m2z + m2w + m3z + m3w)
        vx, vy, w, slip = s.vx_mps, s.vy_mps, s.w_radps, s.slip_mps
        data = _WHEELS % (ts, v1, v2, v3, v4, v5, v6, vx, vy, w, slip)
        self._put(self._wheels, t_ns, data, v1 + v2 + v3 + v4 + v5 + v6 + vx + vy + w + slip)
        c1, c2, c3, c4, c5, c6 = s.driver_temps_c
        d, k = s.derate_factor, s.speed_scale_k
        data = _DRIVERS % (ts, c1, c2, c3, c4, c5, c6, d, k)
        self._put(self._drivers, t_ns, data, c1 + c2 + c3 + c4 + c5 + c6 + d + k)

    def status(self, t_ns: int, route_index: int, mode: str) -> None:
        """Write the executive's route and mode."""
        data = {"timestamp": _time_obj(t_ns), "route_index": route_index, "mode": mode}
        self._w.message(self._ch[tp.STATUS], t_ns, dumps(data).encode())

    def gps(self, f: GpsFix) -> None:
        """Write a GPS fix as foxglove.LocationFix (diagonal covariance from sigma)."""
        t_ns = round(f.t_s * _NS)
        var = f.sigma_m * f.sigma_m
        lat, lon = f.lat, f.lon
        sec, nsec = divmod(t_ns, _NS)
        data = _GPS % (_TIME % (sec, nsec), lat, lon, var, var, 4.0 * var)
        self._put(self._gps, t_ns, data, lat + lon + 4.0 * var)

    def compass(self, c: CompassReading) -> None:
        """Write a compass reading (ENU yaw and compass degrees) with the gyro rate."""
        t_ns = round(c.t_s * _NS)
        yaw, gyro = c.yaw_rad, c.gyro_radps
        heading = math.degrees(math.pi / 2 - yaw) % 360.0
        sec, nsec = divmod(t_ns, _NS)
        data = _COMPASS % (_TIME % (sec, nsec), yaw, heading, gyro)
        self._put(self._compass, t_ns, data, yaw + gyro)

    def sonar(self, r: SonarReading) -> None:
        """Write one sonar ranging (range null when nothing echoed)."""
        t_ns = round(r.t_s * _NS)
        bearing = r.bearing_body_rad
        rng = r.range_m
        sec, nsec = divmod(t_ns, _NS)
        ts = _TIME % (sec, nsec)
        if rng is None:
            data = _SONAR % (ts, r.index, bearing, b"null")
            self._put(self._sonar, t_ns, data, bearing)
        else:
            data = _SONAR % (ts, r.index, bearing, b"%.4f" % rng)
            self._put(self._sonar, t_ns, data, bearing + rng)

    def camera(self, f: CameraFrame) -> None:
        """Write a camera frame with its pose, field of view, scan id and targets."""
        t_ns = round(f.t_s * _NS)
        data = _CAMERA % (
            _TIME % divmod(t_ns, _NS),
            f.x_m,
            f.y_m,
            f.yaw_rad,
            f.hfov_rad,
            f.range_m,
            json.dumps(f.scan_id).encode(),
            json.dumps(list(f.targets_in_view)).encode(),
        )
        self._w.message(self._ch[tp.CAMERA], t_ns, _finite(data))

    def log(self, t_ns: int, level: int, message: str, name: str) -> None:
        """Write a foxglove.Log."""
        data = {
            "timestamp": _time_obj(t_ns),
            "level": level,
            "message": message,
            "name": name,
            "file": "",
            "line": 0,
        }
        self._w.message(self._ch[tp.EVENTS], t_ns, dumps(data).encode())

    def geojson(self, t_ns: int, text: str) -> None:
        """Write a foxglove.GeoJSON."""
        data = {"geojson": text}
        self._w.message(self._ch[tp.MISSION_GEOJSON], t_ns, dumps(data).encode())
