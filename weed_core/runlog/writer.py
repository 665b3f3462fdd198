"""McapRecorder: a :class:`~weed_core.sim.recorder.Recorder` writing an MCAP log as the run goes.

Messages are JSON with vendored JSON Schemas (``foxglove.*`` where Foxglove has one, ``weed.*``
otherwise; see :mod:`weed_core.runlog.topics`). They are formatted from fixed templates with
``%`` rather than ``json.dumps`` (about 1 us against 6 us a message) because the simulator logs
~100 messages per simulated second and must reach 1000x real time. Precision: positions 0.1 mm,
angles 1e-7 rad (quaternions) or 1e-6 rad, speeds 1e-5 m/s, temperatures 1e-3 deg C.
Log time is simulation time in integer nanoseconds, never the wall clock.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from types import TracebackType
from typing import IO, Any

from mcap.writer import CompressionType

from weed_core.robot.config import RobotConfig
from weed_core.runlog import topics as tp
from weed_core.runlog.mcap_write import ChunkedWriter
from weed_core.runlog.schemas import ALL as SCHEMAS
from weed_core.sim.recorder import (
    CameraFrame,
    CompassReading,
    Event,
    GpsFix,
    RunHeader,
    SonarReading,
    StateSample,
)

LIBRARY = "weed-runlog/1"

_NS = 1_000_000_000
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


def _finite(data: bytes) -> bytes:
    """Replace the ``nan``/``inf`` that ``%f`` prints by JSON ``null`` (no key of ours has them)."""
    if b"nan" in data or b"inf" in data:
        return _NONFINITE.sub(b"null", data)
    return data


def _same(data: bytes) -> bytes:
    return data


def _all_finite(s: StateSample) -> bool:
    """Tell whether every float of a state sample is finite (one sum: NaN and inf propagate)."""
    total = (
        s.x_m
        + s.y_m
        + s.yaw_rad
        + s.est_x_m
        + s.est_y_m
        + s.est_yaw_rad
        + s.vx_mps
        + s.vy_mps
        + s.w_radps
        + sum(s.module_angles_rad)
        + sum(s.module_target_angles_rad)
        + sum(s.wheel_speeds_mps)
        + sum(s.driver_temps_c)
        + s.derate_factor
        + s.speed_scale_k
        + s.slip_mps
    )
    return math.isfinite(total)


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
    return json.dumps(_json_safe(value), separators=(",", ":"), allow_nan=False)


def _compression_name(compression: str | CompressionType) -> str:
    if isinstance(compression, CompressionType):
        return {CompressionType.ZSTD: "zstd", CompressionType.LZ4: "lz4"}.get(compression, "")
    name = compression.lower()
    return "" if name == "none" else name


class McapRecorder:
    """Write a run to an MCAP file (or binary stream) while it happens.

    Parameters
    ----------
    path_or_stream : path or writable binary stream
        A path is opened (and closed at the end); a stream is written and left open.
    chunk_size : int
        Uncompressed bytes per chunk; 64 KiB keeps time-window reads fast.
    compression : "zstd", "lz4", "none" or mcap's ``CompressionType``
    zstd_level : int

    Use as a context manager, or call :meth:`end` (normal end, with the summary) or
    :meth:`close` (end without a summary). A process killed mid-run leaves a file that
    :func:`weed_core.runlog.read_run` reads up to the last complete chunk.
    """

    def __init__(
        self,
        path_or_stream: str | Path | IO[bytes],
        chunk_size: int = 64 * 1024,
        compression: str | CompressionType = CompressionType.ZSTD,
        zstd_level: int = 3,
    ) -> None:
        if isinstance(path_or_stream, str | Path):
            self._stream: IO[bytes] = open(path_or_stream, "wb")  # noqa: SIM115
            self._owns_stream = True
        else:
            self._stream = path_or_stream
            self._owns_stream = False
        self._writer = ChunkedWriter(
            self._stream, chunk_size, _compression_name(compression), zstd_level
        )
        self._ch: dict[str, int] = {}
        self._tf_modules = b""
        self._status: tuple[int, str] | None = None
        self._started = False
        self._closed = False

    # --- Recorder protocol -------------------------------------------------------------------

    def begin(self, header: RunHeader) -> None:
        """Write the header, the schemas and channels, the mission and config, and t=0 messages."""
        if self._started:
            raise RuntimeError("McapRecorder.begin called twice")
        self._started = True
        w = self._writer
        w.start(tp.PROFILE, LIBRARY)
        schema_ids: dict[str, int] = {}
        for name in dict.fromkeys(tp.TOPICS.values()):
            schema_ids[name] = w.add_schema(name, "jsonschema", json.dumps(SCHEMAS[name]).encode())
        for topic, name in tp.TOPICS.items():
            self._ch[topic] = w.add_channel(topic, "json", schema_ids[name], {})
        run = {
            "format": tp.LOG_FORMAT,
            "format_version": str(tp.LOG_FORMAT_VERSION),
            "seed": str(header.seed),
            "origin_lat": repr(float(header.origin_lat)),
            "origin_lon": repr(float(header.origin_lon)),
            "source": header.source,
            "time": "simulation",
            "t0_ns": "0",
            "extra": dumps(header.extra),
        }
        w.add_metadata(tp.META_RUN, run)
        w.add_attachment(tp.ATTACH_MISSION, "application/json", dumps(header.mission).encode(), 0)
        w.add_attachment(
            tp.ATTACH_ROBOT, "application/json", dumps(header.robot_config).encode(), 0
        )
        config = RobotConfig.model_validate(header.robot_config)
        self._tf_modules = b"".join(
            _TF_MODULE % (i + 1, px, py) for i, (px, py) in enumerate(config.module_pivots_m)
        )
        if header.mission_geojson is not None:
            data = {"timestamp": {"sec": 0, "nsec": 0}, "geojson": dumps(header.mission_geojson)}
            w.message(self._ch[tp.MISSION_GEOJSON], 0, dumps(data).encode())

    def state(self, s: StateSample) -> None:
        """Write truth and estimated pose, transforms, modules, wheels, drivers (and status)."""
        t_ns = round(s.t_s * _NS)
        ts = _TIME % divmod(t_ns, _NS)
        ch = self._ch
        msg = self._writer.message
        fin = _same if _all_finite(s) else _finite
        h = 0.5 * s.yaw_rad
        qz, qw = math.sin(h), math.cos(h)
        msg(ch[tp.POSE], t_ns, fin(_POSE % (ts, s.x_m, s.y_m, qz, qw)))
        he = 0.5 * s.est_yaw_rad
        msg(
            ch[tp.POSE_ESTIMATE],
            t_ns,
            fin(_POSE % (ts, s.est_x_m, s.est_y_m, math.sin(he), math.cos(he))),
        )
        a1, a2, a3 = s.module_angles_rad
        tf = (_TF_BODY % (ts, s.x_m, s.y_m, qz, qw)) + (
            self._tf_modules
            % (
                ts,
                math.sin(0.5 * a1),
                math.cos(0.5 * a1),
                ts,
                math.sin(0.5 * a2),
                math.cos(0.5 * a2),
                ts,
                math.sin(0.5 * a3),
                math.cos(0.5 * a3),
            )
        )
        msg(ch[tp.TF], t_ns, fin(tf + _TF_CAMERA % ts))
        v = s.wheel_speeds_mps
        msg(
            ch[tp.MODULES],
            t_ns,
            fin(
                _MODULES
                % (
                    ts,
                    a1,
                    a2,
                    a3,
                    *s.module_target_angles_rad,
                    0.5 * (v[0] + v[1]),
                    0.5 * (v[2] + v[3]),
                    0.5 * (v[4] + v[5]),
                )
            ),
        )
        msg(
            ch[tp.WHEELS],
            t_ns,
            fin(_WHEELS % (ts, *v, s.vx_mps, s.vy_mps, s.w_radps, s.slip_mps)),
        )
        msg(
            ch[tp.DRIVERS],
            t_ns,
            fin(_DRIVERS % (ts, *s.driver_temps_c, s.derate_factor, s.speed_scale_k)),
        )
        status = (s.route_index, s.mode)
        if status != self._status:
            self._status = status
            data = {"timestamp": _time_obj(t_ns), "route_index": s.route_index, "mode": s.mode}
            msg(ch[tp.STATUS], t_ns, dumps(data).encode())

    def gps(self, f: GpsFix) -> None:
        """Write a GPS fix as foxglove.LocationFix (diagonal covariance from sigma)."""
        t_ns = round(f.t_s * _NS)
        var = f.sigma_m * f.sigma_m
        data = _GPS % (_TIME % divmod(t_ns, _NS), f.lat, f.lon, var, var, 4.0 * var)
        self._writer.message(self._ch[tp.GPS], t_ns, _finite(data))

    def compass(self, c: CompassReading) -> None:
        """Write a compass reading (ENU yaw and compass degrees) with the gyro rate."""
        t_ns = round(c.t_s * _NS)
        heading = math.degrees(math.pi / 2 - c.yaw_rad) % 360.0
        data = _COMPASS % (_TIME % divmod(t_ns, _NS), c.yaw_rad, heading, c.gyro_radps)
        self._writer.message(self._ch[tp.COMPASS], t_ns, _finite(data))

    def sonar(self, r: SonarReading) -> None:
        """Write one sonar ranging (range null when nothing echoed)."""
        t_ns = round(r.t_s * _NS)
        rng = b"null" if r.range_m is None else b"%.4f" % r.range_m
        data = _SONAR % (_TIME % divmod(t_ns, _NS), r.index, r.bearing_body_rad, rng)
        self._writer.message(self._ch[tp.SONAR], t_ns, _finite(data))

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
        self._writer.message(self._ch[tp.CAMERA], t_ns, _finite(data))

    def event(self, e: Event) -> None:
        """Write an event as foxglove.Log: name = kind, message = text, then a line of JSON data."""
        t_ns = round(e.t_s * _NS)
        data = {
            "timestamp": _time_obj(t_ns),
            "level": int(e.level),
            "message": f"{e.message}\n{dumps(e.data)}",
            "name": e.kind,
            "file": "",
            "line": 0,
        }
        self._writer.message(self._ch[tp.EVENTS], t_ns, dumps(data).encode())

    def end(self, summary: dict[str, Any]) -> None:
        """Write the summary as metadata and finish the file (index, summary section, footer)."""
        if not self._started:
            raise RuntimeError("McapRecorder.end called before begin")
        self._writer.add_metadata(tp.META_SUMMARY, {"json": dumps(summary)})
        self.close()

    # --- lifecycle -----------------------------------------------------------------------------

    def close(self) -> None:
        """Finish the file without a summary if :meth:`end` was not called; close owned files."""
        if self._closed:
            return
        self._closed = True
        if self._started:
            self._writer.finish()
        if self._owns_stream:
            self._stream.close()
        else:
            self._stream.flush()

    def __enter__(self) -> McapRecorder:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


def _time_obj(t_ns: int) -> dict[str, int]:
    sec, nsec = divmod(t_ns, _NS)
    return {"sec": sec, "nsec": nsec}
