"""JSON encoding of our topics: readable, and checked by JSON Schema.

The high-rate messages (states, GPS, compass, sonar) are not formatted one by one: the encoder
packs a batch of samples' numbers into rows of bytes and, every ``BATCH_STATES`` states, lays
the batch's messages out at once with numpy (:mod:`weed_core.runlog.batch`), then cuts the batch
into chunks by time: a chunk holds each topic's messages of its time window, topic after topic
(each topic in time order, chunk after chunk; across topics, time order holds between chunks,
not inside one: readers that need it merge by the message index, as the MCAP readers do).
Numbers are fixed-point, right-aligned in fields as wide as the batch needs (JSON allows the
spaces). Precision: positions 0.1 mm, quaternions 1e-7, other angles 1e-6 rad, speeds 1e-5
m/s, temperatures 1e-3 deg C, latitude/longitude 1e-10 deg. NaN and inf become ``null`` (JSON
has neither). Camera frames, events, the status and the mission's GeoJSON are formatted when
they come, and wait in the batch for their chunk. The only encoding we write: with that fixed
precision a log compresses to about four fifths of a protobuf one of full doubles and reads
2.5 times faster (msgspec; ``docs/runlog.md``).
"""

from __future__ import annotations

import json
import math
import struct
from typing import Any, Final

import msgspec
import numpy as np

from weed_core.runlog import batch
from weed_core.runlog import topics as tp
from weed_core.runlog.mcap_write import MESSAGE_HEADER, ChunkedWriter
from weed_core.runlog.schemas import ALL as SCHEMAS
from weed_core.sim.recorder import CameraFrame, CompassReading, GpsFix, SonarReading, StateSample

_NS: Final = 1_000_000_000
# The slow state topics (estimate, /tf, wheels, drivers) are written on a state at least this
# long after the last one that had them: 5 Hz of the simulator's 10 Hz states. The slack keeps
# "every other state" when state times are rounded; a faster caller gets about 5-7 Hz.
SLOW_PERIOD_NS: Final = tp.SLOW_STATE_PERIOD_NS - 50_000_000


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
    """Dump compact JSON without NaN (the JSON we embed: mission, config, summary, event data).

    msgspec writes it (NaN and infinity as null, other objects by ``str``): the mission and its
    GeoJSON took 30 ms a run through ``json``; a value msgspec refuses (a key that is neither a
    string nor a number) goes through ``json`` as before.
    """
    try:
        return _ENCODE(value).decode()
    except (TypeError, msgspec.EncodeError):
        return json.dumps(_json_safe(value), separators=(",", ":"), allow_nan=False, default=str)


_ENCODE: Final = msgspec.json.Encoder(enc_hook=str).encode
SCHEMA_ENCODING: Final = "jsonschema"
MESSAGE_ENCODING: Final = "json"


def schema_data(name: str) -> bytes:
    """Return the schema record's data for a schema name."""
    return json.dumps(SCHEMAS[name]).encode()


def _time_obj(t_ns: int) -> dict[str, int]:
    sec, nsec = divmod(t_ns, _NS)
    return {"sec": sec, "nsec": nsec}


_STATUS: Final = b'{"timestamp":{"sec":%d,"nsec":%d},"route_index":%d,"mode":%b}'
_CAMERA: Final = (
    b'{"timestamp":{"sec":%d,"nsec":%d},"frame_id":"local_enu",'
    b'"pose":{"x_m":%b,"y_m":%b,"yaw_rad":%b},"hfov_rad":%b,"range_m":%b,"scan_id":%b,"targets":%b}'
)
_PACK_STATE: Final = struct.Struct("<q12d").pack
_PACK_SLOW: Final = struct.Struct("<21d").pack
_PACK_GPS: Final = struct.Struct("<q3d").pack
_PACK_COMPASS: Final = struct.Struct("<q2d").pack
_PACK_SONAR: Final = struct.Struct("<q3d").pack
_HEADER: Final = MESSAGE_HEADER.pack
# /tf is written on every TF_EVERY-th slow state (2.5 Hz): only Foxglove's 3D panel reads it,
# and it interpolates between transforms; it is a third of the log's bytes at 5 Hz
TF_EVERY: Final = 2
BATCH_STATES: Final = 8192  # 819.2 simulated seconds at the simulator's 10 Hz
BATCH_MESSAGES: Final = 65536  # a batch of sensor readings alone (an imported log) ends here


class JsonEncoder:
    """Write each sample as JSON messages on the recorder's channels, a batch at a time.

    The batch is written when it holds ``BATCH_STATES`` states or ``BATCH_MESSAGES`` messages,
    and by :meth:`flush` (the recorder calls it before any record outside chunks and at the
    end); its chunks are written at once. A process killed mid-run loses its open batch.
    """

    def __init__(
        self,
        writer: ChunkedWriter,
        channels: dict[str, int],
        pivots_m: tuple[tuple[float, float], ...],
    ) -> None:
        self._w = writer
        self._ch = channels
        self._pivots = pivots_m
        self._pose = channels[tp.POSE]
        self._pose_est = channels[tp.POSE_ESTIMATE]
        self._tf = channels[tp.TF]
        self._modules = channels[tp.MODULES]
        self._wheels = channels[tp.WHEELS]
        self._drivers = channels[tp.DRIVERS]
        self._gps = channels[tp.GPS]
        self._compass = channels[tp.COMPASS]
        self._sonar = channels[tp.SONAR]
        self._channels = (
            self._pose,
            self._modules,
            self._pose_est,
            self._tf,
            self._wheels,
            self._drivers,
            self._gps,
            self._compass,
            self._sonar,
        )
        self._next_slow_ns = -(2**62)
        self._status_route = -1
        self._status_mode = ""
        self._count = 0  # samples and messages in the batch
        # packed rows (little-endian; batch.batch_rows reads them): time in ns, then the
        # numbers; a row packs faster than its numbers append to a list, and numpy reads the
        # rows without converting each number
        self._st = bytearray()  # t, x y yaw, a1..a3 t1..t3 m1..m3
        self._st_route: list[int] = []
        self._st_mode: list[str] = []
        self._st_slow: list[int] = []  # 0 a state only, 1 also the slow topics, 2 and /tf
        self._slow_count = 0
        self._sl = bytearray()  # estimate x y yaw, wheels v1..v6 vx vy w slip, c1..c6 d k
        self._gps_b = bytearray()  # t, lat lon sigma
        self._cmp_b = bytearray()  # t, yaw gyro
        self._son_b = bytearray()  # t, index bearing range (NaN: no echo)
        self._other: list[tuple[int, int, bytes]] = []  # channel, time, message record

    # --- samples -------------------------------------------------------------------------------

    def state(self, s: StateSample) -> None:
        """Add one state: pose and modules; every 0.2 s also estimate, transforms, wheels and
        drivers (``docs/runlog.md`` has the rates); the route and mode when they change, and
        again in every chunk, so that a time-window read finds the value nearby."""
        t_ns = round(s.t_s * _NS)
        slow = t_ns >= self._next_slow_ns
        if slow:
            self._next_slow_ns = t_ns + SLOW_PERIOD_NS
        self._count += 1
        a1, a2, a3 = s.module_angles_rad
        t1, t2, t3 = s.module_target_angles_rad
        v1, v2, v3, v4, v5, v6 = s.wheel_speeds_mps
        m1, m2, m3 = 0.5 * (v1 + v2), 0.5 * (v3 + v4), 0.5 * (v5 + v6)
        x, y, yaw = s.x_m, s.y_m, s.yaw_rad
        self._st += _PACK_STATE(t_ns, x, y, yaw, a1, a2, a3, t1, t2, t3, m1, m2, m3)
        self._st_route.append(s.route_index)
        self._st_mode.append(s.mode)
        if not slow:
            self._st_slow.append(0)
        else:
            self._st_slow.append(2 if self._slow_count % TF_EVERY == 0 else 1)
            self._slow_count += 1
            c1, c2, c3, c4, c5, c6 = s.driver_temps_c
            self._sl += _PACK_SLOW(
                s.est_x_m,
                s.est_y_m,
                s.est_yaw_rad,
                v1,
                v2,
                v3,
                v4,
                v5,
                v6,
                s.vx_mps,
                s.vy_mps,
                s.w_radps,
                s.slip_mps,
                c1,
                c2,
                c3,
                c4,
                c5,
                c6,
                s.derate_factor,
                s.speed_scale_k,
            )
        if len(self._st_route) >= BATCH_STATES:
            self.flush()

    def gps(self, f: GpsFix) -> None:
        """Add a GPS fix: foxglove.LocationFix (diagonal covariance from sigma)."""
        self._count += 1
        self._gps_b += _PACK_GPS(round(f.t_s * _NS), f.lat, f.lon, f.sigma_m)
        self._check_size()

    def compass(self, c: CompassReading) -> None:
        """Add a compass reading (ENU yaw and compass degrees) with the gyro rate."""
        self._count += 1
        self._cmp_b += _PACK_COMPASS(round(c.t_s * _NS), c.yaw_rad, c.gyro_radps)
        self._check_size()

    def sonar(self, r: SonarReading) -> None:
        """Add one sonar ranging (range null when nothing echoed)."""
        self._count += 1
        rng = r.range_m
        bearing = r.bearing_body_rad
        t_ns = round(r.t_s * _NS)
        self._son_b += _PACK_SONAR(t_ns, float(r.index), bearing, math.nan if rng is None else rng)
        self._check_size()

    def _check_size(self) -> None:
        if self._count >= BATCH_MESSAGES:
            self.flush()

    def _add(self, channel: int, t_ns: int, data: bytes) -> None:
        """Add a message formatted already; it waits in the batch for its chunk."""
        self._count += 1
        self._other.append((channel, t_ns, _record(channel, t_ns, data)))
        self._check_size()

    def camera(self, f: CameraFrame) -> None:
        """Add a camera frame with its pose, field of view, scan id and targets."""
        t_ns = round(f.t_s * _NS)
        sec, nsec = divmod(t_ns, _NS)
        data = _CAMERA % (
            sec,
            nsec,
            _num(f.x_m, 4),
            _num(f.y_m, 4),
            _num(f.yaw_rad, 6),
            _num(f.hfov_rad, 6),
            _num(f.range_m, 4),
            json.dumps(f.scan_id).encode(),
            json.dumps(list(f.targets_in_view)).encode(),
        )
        self._add(self._ch[tp.CAMERA], t_ns, data)

    def log(self, t_ns: int, level: int, message: str, name: str) -> None:
        """Add a foxglove.Log."""
        data = {
            "timestamp": _time_obj(t_ns),
            "level": level,
            "message": message,
            "name": name,
            "file": "",
            "line": 0,
        }
        self._add(self._ch[tp.EVENTS], t_ns, dumps(data).encode())

    def geojson(self, t_ns: int, text: str) -> None:
        """Add a foxglove.GeoJSON."""
        self._add(self._ch[tp.MISSION_GEOJSON], t_ns, dumps({"geojson": text}).encode())

    # --- writing a batch -----------------------------------------------------------------------

    def flush(self) -> None:
        """Write the batch: lay its messages out, cut them into chunks by time and write them."""
        if not self._count:
            return
        blocks = batch.batch_rows(
            bytes(self._st),
            bytes(self._sl),
            (bytes(self._gps_b), bytes(self._cmp_b), bytes(self._son_b)),
            self._st_slow,
            self._channels,
            self._pivots,
        )
        other = self._other
        times = [b.times for b in blocks]
        sizes = [np.full(len(b.times), b.size, dtype=np.int64) for b in blocks]
        times.append(np.array([m[1] for m in other], dtype=np.int64))
        sizes.append(np.array([len(m[2]) for m in other], dtype=np.int64))
        cut = batch.windows(times, sizes, self._w.chunk_size)
        extras = other + self._statuses(blocks[0].times, cut.edges)
        w = self._w
        for chunk in batch.chunks(list(zip(self._channels, blocks, strict=True)), extras, cut):
            w.chunk(chunk.parts, chunk.index, chunk.start_ns, chunk.end_ns)
        self._clear()

    def _statuses(self, state_ns: np.ndarray, edges: np.ndarray) -> list[tuple[int, int, bytes]]:
        """The executive's route and mode at the batch's states where they change, and at the
        first state of each chunk, so that a time-window read finds the value nearby."""
        routes, modes = self._st_route, self._st_mode
        firsts = set(np.searchsorted(state_ns, edges, side="left").tolist())
        firsts.add(0)
        channel = self._ch[tp.STATUS]
        route0, mode0 = self._status_route, self._status_mode
        out: list[tuple[int, int, bytes]] = []
        for i, t_ns in enumerate(state_ns.tolist()):
            route, mode = routes[i], modes[i]
            if route != route0 or mode != mode0 or i in firsts:
                route0, mode0 = route, mode
                sec, nsec = divmod(t_ns, _NS)
                data = _STATUS % (sec, nsec, route, json.dumps(mode).encode())
                out.append((channel, t_ns, _record(channel, t_ns, data)))
        self._status_route, self._status_mode = route0, mode0
        return out

    def _clear(self) -> None:
        self._count = 0
        self._st.clear()
        self._st_slow.clear()
        self._st_route.clear()
        self._st_mode.clear()
        self._sl.clear()
        self._gps_b.clear()
        self._cmp_b.clear()
        self._son_b.clear()
        self._other.clear()


def _record(channel: int, t_ns: int, data: bytes) -> bytes:
    """The MCAP message record of ``data`` (log time = publish time = ``t_ns``)."""
    return _HEADER(5, 22 + len(data), channel, 0, t_ns, t_ns) + data


def _num(x: float, digits: int) -> bytes:
    """``x`` with ``digits`` decimals, or null when not finite."""
    return b"%.*f" % (digits, x) if math.isfinite(x) else b"null"
