"""The chunk-by-chunk reader gives exactly what the message-by-message reader gives, on real files.

``read_run`` decodes each channel's messages of a chunk together (``_read(batched=True)``);
``_read(batched=False)`` is the message-wise reference. Every RunData field must agree bit for
bit (NaN where NaN), for our logs in every compression, windows, a crashed log,
foxglove-sdk and hand-written logs, and logs with irregular messages.
"""

from __future__ import annotations

import dataclasses
import json
import math
import struct
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap.writer import CompressionType, Writer
from runlog_util import write_sdk_fixes, write_synthetic

from weed_core.runlog import CorruptLogError, EmptyLogError, RunData, RunLogError, read_run
from weed_core.runlog import topics as tp
from weed_core.runlog.mcap_records import MAGIC
from weed_core.runlog.reader import RUN_TOPICS, _read

REPLAY_TOPICS = {tp.POSE, tp.MODULES, tp.STATUS, tp.CAMERA, tp.EVENTS}


def assert_identical(got: RunData, want: RunData) -> None:
    """Assert two RunData are equal field by field: same shapes, dtypes, bits (NaN as NaN)."""
    for f in dataclasses.fields(want):
        a, b = getattr(got, f.name), getattr(want, f.name)
        if isinstance(b, np.ndarray):
            assert a.shape == b.shape and a.dtype == b.dtype, f.name
            assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), f.name
        else:
            assert a == b, f.name


def _both(path: Path, *args: Any, **kw: Any) -> RunData:
    """Read both ways and assert the same RunData, or the same error."""
    try:
        want = _read(path, *args, batched=False, **kw)
    except RunLogError as exc:
        with pytest.raises(type(exc)) as info:
            _read(path, *args, **kw)
        assert str(info.value) == str(exc)
        raise
    got = _read(path, *args, **kw)
    assert_identical(got, want)
    return got


WINDOWS = [(None, None), (0.0, 0.0), (30.0, 42.5), (59.95, None), (None, 3.0), (20.05, 20.15)]


@pytest.mark.parametrize(
    "options",
    [
        {},
        {"compression": "lz4"},
        {"compression": "none", "chunk_size": 4096},
    ],
)
def test_our_logs_read_the_same_batched_as_message_by_message(
    tmp_path: Path, options: dict[str, Any]
) -> None:
    path = tmp_path / "run.mcap"
    write_synthetic(path, duration_s=60.0, **options)
    for start, end in WINDOWS:
        _both(path, start, end)
    with pytest.raises(EmptyLogError):  # after the end: no samples, the same error both ways
        _both(path, 500.0, 600.0)
    full = _both(path)
    assert len(full.t_s) == 601 and len(full.sonar_t_s) > 800 and len(full.gps_t_s) == 241
    assert np.isfinite(full.yaw_rad).all() and np.isfinite(full.driver_temps_c).all()


def test_a_crashed_log_reads_the_same_batched(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    write_synthetic(path, duration_s=60.0)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])  # no summary: the linear scan finds the chunks
    run = _both(path)
    assert 10 < len(run.t_s) < 601
    _both(path, 5.0, 15.0)


def test_a_foxglove_sdk_log_reads_the_same_batched(tmp_path: Path) -> None:
    path = tmp_path / "robot.mcap"
    write_sdk_fixes(path, 300, heading=True)
    run = _both(path)
    assert len(run.t_s) == 300 and len(run.compass_t_s) == 300
    _both(path, 10.0, 20.0)
    _both(path, topics=REPLAY_TOPICS)  # a log without poses is still its GPS track


def _write(path: Path, messages: list[tuple[str, int, Any]], chunk_size: int = 1024) -> None:
    """Write JSON messages (topic, log time ns, dict or raw bytes) with the mcap library."""
    with path.open("wb") as f:
        w = Writer(f, compression=CompressionType.ZSTD, chunk_size=chunk_size)
        w.start("", "handwritten")
        channels: dict[str, int] = {}
        for topic, name in tp.TOPICS.items():
            sid = w.register_schema(name, "jsonschema", b"{}")
            channels[topic] = w.register_channel(topic, "json", sid)
        mission = {"origin": {"lat": 51.18, "lon": -2.03}}
        w.add_attachment(0, 0, tp.ATTACH_MISSION, "application/json", json.dumps(mission).encode())
        for topic, t_ns, msg in messages:
            data = msg if isinstance(msg, bytes) else json.dumps(msg).encode()
            w.add_message(channels[topic], t_ns, data, t_ns)
        w.finish()


def _pose(x: float, yaw: float) -> dict[str, Any]:
    q = {"x": 0, "y": 0, "z": math.sin(yaw / 2), "w": math.cos(yaw / 2)}
    return {"pose": {"position": {"x": x, "y": 2 * x, "z": 0}, "orientation": q}}


def _state(i: int) -> list[tuple[str, int, Any]]:
    t = i * 100_000_000
    return [
        (tp.POSE, t, _pose(0.1 * i, 0.01 * i)),
        (tp.POSE_ESTIMATE, t, _pose(0.1 * i + 0.01, 0.01 * i)),
        (tp.MODULES, t, {"angles_rad": [0.1, 0.2, 0.3], "target_angles_rad": [0, 0, 0]}),
        (
            tp.WHEELS,
            t,
            {"speeds_mps": [1.0] * 6, "vx_mps": 1, "vy_mps": 0, "w_radps": 0, "slip_mps": None},
        ),
        (tp.DRIVERS, t, {"temps_c": [30.0] * 6, "derate_factor": 1.0, "speed_scale_k": 1.0}),
        (tp.COMPASS, t, {"yaw_rad": 0.01 * i, "gyro_radps": 0.0}),
        (tp.SONAR, t, {"index": i % 6, "bearing_body_rad": 0.5, "range_m": None}),
    ]


ODD: list[tuple[str, Any]] = [
    (tp.POSE, {"pose": {"position": {"x": "1.5", "y": 1}, "orientation": {"w": 1}}}),
    (tp.POSE_ESTIMATE, {"pose": None}),
    (tp.MODULES, {"angles_rad": [0.1, True], "target_angles_rad": "none"}),
    (tp.WHEELS, {"speeds_mps": [1.0] * 7, "vx_mps": False}),
    (tp.DRIVERS, {"temps_c": [30.0] * 6, "derate_factor": [1.0]}),
    (tp.COMPASS, {"yaw_rad": 10**400}),
    (tp.SONAR, {"index": 2, "bearing_body_rad": 0.5, "range_m": "far"}),
    (tp.POSE, b'  {"pose": {"position": {"x": 7, "y": 8}, "orientation": {}}}  \n'),
    (tp.CAMERA, {"pose": [1, 2], "targets": "ab", "scan_id": 3}),
    (tp.STATUS, {"route_index": "2", "mode": None}),
    (tp.EVENTS, {"name": "odd", "level": "WARNING", "message": "m\n{not json"}),
    (tp.GPS, {"latitude": 51.18, "longitude": -2.03, "position_covariance_type": "KNOWN"}),
]


def test_irregular_messages_among_regular_ones_read_the_same_batched(tmp_path: Path) -> None:
    messages = [m for i in range(200) for m in _state(i)]
    for k, (topic, msg) in enumerate(ODD):  # one odd message in several chunks
        messages.insert(37 * (k + 1), (topic, messages[37 * (k + 1)][1], msg))
    path = tmp_path / "odd.mcap"
    _write(path, messages)
    run = _both(path)
    assert len(run.t_s) == 202  # the two odd poses are samples too
    _both(path, 2.0, 9.0)
    _both(path, topics=REPLAY_TOPICS)


def test_two_channels_on_one_topic_keep_their_file_order(tmp_path: Path) -> None:
    path = tmp_path / "two.mcap"
    with path.open("wb") as f:
        w = Writer(f, compression=CompressionType.ZSTD, chunk_size=100_000)
        w.start("", "handwritten")
        sid = w.register_schema("foxglove.PoseInFrame", "jsonschema", b"{}")
        a, b = w.register_channel(tp.POSE, "json", sid), w.register_channel(tp.POSE, "json", sid)
        mission = {"origin": {"lat": 51.18, "lon": -2.03}}
        w.add_attachment(0, 0, tp.ATTACH_MISSION, "application/json", json.dumps(mission).encode())
        for i in range(50):  # same instants on both: only file order tells them apart
            t = i * 10**8
            for cid, x in ((b, -i), (a, i)) if i % 2 else ((a, i), (b, -i)):
                w.add_message(cid, t, json.dumps(_pose(x, 0.0)).encode(), t)
        w.finish()
    run = _both(path)
    assert len(run.t_s) == 100 and run.x_m[2] == -1.0 and run.x_m[3] == 1.0


def test_a_message_that_is_not_json_is_named_in_a_batch_too(tmp_path: Path) -> None:
    messages = [m for i in range(20) for m in _state(i)]
    messages.insert(30, (tp.WHEELS, messages[30][1], b'{"speeds_mps": [1, 2'))
    path = tmp_path / "bad.mcap"
    _write(path, messages)
    with pytest.raises(RunLogError, match=r"a message on /robot/wheels is not JSON"):
        read_run(path)


def _record(op: int, body: bytes) -> bytes:
    return struct.pack("<BQ", op, len(body)) + body


def _string(text: str) -> bytes:
    return struct.pack("<I", len(text)) + text.encode()


@pytest.mark.parametrize("batched", [True, False])
def test_a_message_record_shorter_than_its_header_is_corrupt(tmp_path: Path, batched: bool) -> None:
    channel = struct.pack("<HH", 1, 0) + _string(tp.POSE) + _string("json") + struct.pack("<I", 0)
    good = struct.pack("<HIQQ", 1, 0, 5, 5) + json.dumps(_pose(1.0, 0.0)).encode()
    records = _record(5, good) + _record(5, struct.pack("<HQ", 1, 7)) + _record(5, good)
    chunk = struct.pack("<QQQI", 5, 7, len(records), 0) + _string("")
    chunk += struct.pack("<Q", len(records)) + records
    path = tmp_path / "short.mcap"
    path.write_bytes(
        MAGIC + _record(1, _string("") + _string("hand")) + _record(4, channel) + _record(6, chunk)
    )
    with pytest.raises(CorruptLogError, match="a message record is too short"):
        _read(path, batched=batched)


def test_topics_read_only_those_fields_and_the_rest_is_empty(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    write_synthetic(path, duration_s=30.0)
    full = read_run(path)
    part = _both(path, topics=REPLAY_TOPICS)
    for name in ("t_s", "x_m", "y_m", "yaw_rad", "module_angles_rad", "route_index", "frame_t_s"):
        assert np.array_equal(getattr(part, name), getattr(full, name)), name
    assert part.mode == full.mode and part.events == full.events
    assert part.frame_targets == full.frame_targets
    assert np.isnan(part.est_x_m).all() and np.isnan(part.wheel_speeds_mps).all()
    assert np.isnan(part.driver_temps_c).all()
    assert len(part.gps_t_s) == len(part.compass_t_s) == len(part.sonar_t_s) == 0
    only_pose = _both(path, topics=set())  # the pose is always read: it is the time base
    assert np.array_equal(only_pose.x_m, full.x_m) and (only_pose.route_index == -1).all()
    with_gps = _both(path, 5.0, 10.0, topics={tp.GPS, tp.COMPASS})
    assert len(with_gps.gps_t_s) == 21 and len(with_gps.compass_t_s) == 51
    assert_identical(_both(path, topics=RUN_TOPICS), full)


def test_an_unknown_topic_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    write_synthetic(path, duration_s=5.0)
    with pytest.raises(ValueError, match="reads no topic /tf"):
        read_run(path, topics={tp.POSE, tp.TF})
