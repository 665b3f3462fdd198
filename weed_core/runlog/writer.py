"""McapRecorder: a :class:`~weed_core.sim.recorder.Recorder` writing an MCAP log as the run goes.

The recorder owns the file's life: header, schemas and channels, the embedded mission, robot
configuration and summary, and the status-on-change logic. Encoding a sample into messages is
the job of :class:`~weed_core.runlog.encode_json.JsonEncoder` (the one encoding we write; see
``docs/runlog.md`` for why). Log time is simulation time in integer nanoseconds, never the wall
clock.
"""

from __future__ import annotations

import io
from pathlib import Path
from types import TracebackType
from typing import IO, Any

from mcap.writer import CompressionType

from weed_core.robot.config import RobotConfig
from weed_core.runlog import topics as tp
from weed_core.runlog.encode_json import (
    MESSAGE_ENCODING,
    SCHEMA_ENCODING,
    JsonEncoder,
    dumps,
    schema_data,
)
from weed_core.runlog.mcap_write import ChunkedWriter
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
        Uncompressed bytes per chunk (about 17 simulated seconds of a run): small enough for
        fast time-window reads, large enough that the cost per chunk stays small.
    compression : "zstd", "lz4", "none" or mcap's ``CompressionType``
    zstd_level : int
        1 by default: the finale's log is 3 % larger than at zstd's default 3 (6.08 against
        5.91 MB) and costs about 0.06 s less CPU (``bench/bench_log_cost.py``).
    background : bool
        Compress and write full chunks in a worker thread (zstd releases the GIL). Off by
        default: with the faster simulator, handing the GIL to and fro cost more than the
        compression it moved (finale, quiet machine: 1.05 s CPU and 0.95 s wall in the thread
        against 0.90 s and 0.90 s inline, ``bench/bench_log_cost.py --repeat 5``).

    Use as a context manager, or call :meth:`end` (normal end, with the summary) or
    :meth:`close` (end without a summary). A process killed mid-run leaves a file that
    :func:`weed_core.runlog.read_run` reads up to the end of the last batch the encoder wrote
    (a batch is 8192 states, 819 simulated seconds; its chunks are written together).
    """

    def __init__(
        self,
        path_or_stream: str | Path | IO[bytes],
        chunk_size: int = 256 * 1024,
        compression: str | CompressionType = CompressionType.ZSTD,
        *,
        zstd_level: int = 1,
        background: bool = False,
    ) -> None:
        # check the settings before a file is created
        writer_args = (chunk_size, _compression_name(compression), zstd_level, background)
        ChunkedWriter(io.BytesIO(), *writer_args)
        if isinstance(path_or_stream, str | Path):
            self._stream: IO[bytes] = open(path_or_stream, "wb")  # noqa: SIM115
            self._owns_stream = True
        else:
            self._stream = path_or_stream
            self._owns_stream = False
        self._writer = ChunkedWriter(self._stream, *writer_args)
        self._ch: dict[str, int] = {}
        self._enc: JsonEncoder | None = None
        self._closed = False

    # --- Recorder protocol -------------------------------------------------------------------

    def begin(self, header: RunHeader) -> None:
        """Write the header, the schemas and channels, the mission and config, and t=0 messages."""
        if self._enc is not None:
            raise RuntimeError("McapRecorder.begin called twice")
        w = self._writer
        w.start(tp.PROFILE, LIBRARY)
        schema_ids: dict[str, int] = {}
        for name in dict.fromkeys(tp.TOPICS.values()):
            schema_ids[name] = w.add_schema(name, SCHEMA_ENCODING, schema_data(name))
        for topic, name in tp.TOPICS.items():
            self._ch[topic] = w.add_channel(topic, MESSAGE_ENCODING, schema_ids[name], {})
        run = {
            "format": tp.LOG_FORMAT,
            "format_version": str(tp.LOG_FORMAT_VERSION),
            "seed": str(header.seed) if header.seed >= 0 else "",  # < 0: imported, no seed
            "origin_lat": repr(float(header.origin_lat)),
            "origin_lon": repr(float(header.origin_lon)),
            "source": header.source,
            "time": "simulation",
            "t0_ns": "0",
            "extra": dumps(header.extra),
        }
        w.add_metadata(tp.META_RUN, run)
        w.add_attachment(tp.ATTACH_MISSION, "application/json", dumps(header.mission).encode(), 0)
        robot = dumps(header.robot_config).encode()
        w.add_attachment(tp.ATTACH_ROBOT, "application/json", robot, 0)
        pivots = RobotConfig.model_validate(header.robot_config).module_pivots_m
        enc = self._enc = JsonEncoder(w, self._ch, pivots)
        # The simulator calls the sample methods tens of times a simulated second: unless a
        # subclass or the instance replaces them, they are the compiled encoder's own from now
        # on, without a call through this interpreted class.
        mine = vars(self)
        for name in ("state", "gps", "compass", "sonar", "camera"):
            if name not in mine and getattr(type(self), name) is getattr(McapRecorder, name):
                mine[name] = getattr(enc, name)
        if header.mission_geojson is not None:
            self._enc.geojson(0, dumps(header.mission_geojson))

    def _encoder(self) -> JsonEncoder:
        if self._enc is None:
            raise RuntimeError("McapRecorder: begin must be called before samples")
        return self._enc

    def gps(self, f: GpsFix) -> None:
        """Write a GPS fix as foxglove.LocationFix."""
        self._encoder().gps(f)

    def compass(self, c: CompassReading) -> None:
        """Write a compass reading."""
        self._encoder().compass(c)

    def sonar(self, r: SonarReading) -> None:
        """Write one sonar ranging."""
        self._encoder().sonar(r)

    def camera(self, f: CameraFrame) -> None:
        """Write a camera frame with its pose, field of view, scan id and targets."""
        self._encoder().camera(f)

    def event(self, e: Event) -> None:
        """Write an event as foxglove.Log: name = kind, message = text, then a line of JSON data."""
        enc = self._encoder()
        enc.log(round(e.t_s * _NS), int(e.level), f"{e.message}\n{dumps(e.data)}", e.kind)

    def state(self, s: StateSample) -> None:
        """Write pose and modules; at 5 Hz also estimate, transforms, wheels, drivers (+status)."""
        (self._enc or self._encoder()).state(s)

    def end(self, summary: dict[str, Any]) -> None:
        """Write the summary as metadata and finish the file (index, summary section, footer)."""
        self._encoder().flush()
        self._writer.add_metadata(tp.META_SUMMARY, {"json": dumps(summary)})
        self.close()

    def attach(self, name: str, media_type: str, data: bytes, t_s: float) -> None:
        """Write an attachment (e.g. a camera image of an imported log, ``weed.image/...``)."""
        self._encoder().flush()
        self._writer.add_attachment(name, media_type, data, round(t_s * _NS))

    def metadata(self, name: str, values: dict[str, str]) -> None:
        """Write a metadata record (strings only, as MCAP has them)."""
        self._encoder().flush()
        self._writer.add_metadata(name, values)

    # --- lifecycle -----------------------------------------------------------------------------

    def close(self) -> None:
        """Finish the file without a summary if :meth:`end` was not called; close owned files."""
        if self._closed:
            return
        self._closed = True
        if self._enc is not None:
            try:
                self._enc.flush()
            finally:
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
