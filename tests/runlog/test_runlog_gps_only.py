"""Logs that hold only GPS fixes (and perhaps a compass), as a real robot's may."""

from __future__ import annotations

import json
import math
from pathlib import Path

import foxglove
import numpy as np
import pytest
from foxglove.channels import LocationFixChannel
from foxglove.mcap import MCAPCompression, MCAPWriteOptions
from foxglove.messages import LocationFix, Timestamp
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer
from mcap_protobuf.decoder import DecoderFactory
from runlog_util import write_sdk_fixes

from weed_core.geo import LocalFrame
from weed_core.runlog import read_run, summarize_log
from weed_core.runlog.gps_only import course_over_ground

LAT0, LON0 = 51.18, -2.03
EPOCH_NS = 1_765_000_000 * 10**9  # a robot logs wall-clock time


def _track(n: int = 200, dt_s: float = 0.25) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A robot going east 40 m at 1 m/s, then north; start 100 m east of the mission origin."""
    t = np.arange(n) * dt_s
    s = t * 1.0
    x = 100.0 + np.minimum(s, 40.0)
    y = np.maximum(s - 40.0, 0.0)
    return t, x, y


def _write_foxglove_sdk(path: Path, with_heading: bool) -> tuple[np.ndarray, np.ndarray]:
    t, x, y = _track()
    lat, lon = LocalFrame(LAT0, LON0).to_geodetic_array(x, y)
    ctx = foxglove.Context()
    options = MCAPWriteOptions(compression=MCAPCompression.Zstd, chunk_size=64 * 1024)
    writer = foxglove.open_mcap(str(path), context=ctx, writer_options=options)
    channel = LocationFixChannel("/fix", context=ctx)
    for i in range(len(t)):
        t_ns = EPOCH_NS + round(t[i] * 1e9)
        heading = math.pi / 2 if x[i] < 140.0 else 0.0  # east, then north (clockwise from N)
        extra = {"heading": heading} if with_heading else {}
        channel.log(
            LocationFix(
                timestamp=Timestamp(sec=t_ns // 10**9, nsec=t_ns % 10**9),
                frame_id="gps",
                latitude=float(lat[i]),
                longitude=float(lon[i]),
                altitude=80.0,
                **extra,
            ),
            log_time=t_ns,
        )
    writer.close()
    return x, y


def test_foxglove_sdk_protobuf_log_reads_back_with_the_mcap_library(tmp_path: Path) -> None:
    path = tmp_path / "robot.mcap"
    _write_foxglove_sdk(path, with_heading=False)
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        msgs = list(reader.iter_decoded_messages())
    assert len(msgs) == 200
    schema, channel, _message, decoded = msgs[0]
    assert schema is not None and schema.name == "foxglove.LocationFix"
    assert channel.message_encoding == "protobuf" and abs(decoded.latitude - LAT0) < 0.01


def test_foxglove_sdk_gps_log_becomes_a_track_from_the_first_fix(tmp_path: Path) -> None:
    path = tmp_path / "robot.mcap"
    x, y = _write_foxglove_sdk(path, with_heading=False)
    run = read_run(path)
    assert run.info.source == "robot" and run.info.mission is None
    # origin: the first fix (no mission in the log), so the track starts at (0, 0)
    assert np.allclose(run.x_m, x - x[0], atol=1e-3) and np.allclose(run.y_m, y - y[0], atol=1e-3)
    assert run.t_s[0] == 0.0 and abs(run.t_s[-1] - 199 * 0.25) < 1e-9  # since the first message
    # yaw from course over ground: east, then north (1e-4: the frame at the first fix is turned
    # by the meridian convergence against the one the track was made in)
    assert np.allclose(run.yaw_rad[:150], 0.0, atol=1e-4)
    assert np.allclose(run.yaw_rad[170:], math.pi / 2, atol=1e-4)
    assert run.module_angles_rad.shape == (200, 3) and np.isnan(run.module_angles_rad).all()
    assert np.isnan(run.est_x_m).all() and np.isnan(run.driver_temps_c).all()
    assert (run.route_index == -1).all()
    assert len(run.compass_t_s) == 0


def test_location_fix_heading_serves_as_compass(tmp_path: Path) -> None:
    path = tmp_path / "robot.mcap"
    _write_foxglove_sdk(path, with_heading=True)
    run = read_run(path)
    assert len(run.compass_t_s) == 200
    assert np.allclose(run.compass_yaw_rad[:100], 0.0, atol=1e-9)  # heading 90 deg = east
    assert np.allclose(run.yaw_rad[:100], 0.0, atol=1e-9)


def _write_json(path: Path, schemaless: bool, mission_origin: bool, compass: bool) -> None:
    t, x, y = _track()
    lat, lon = LocalFrame(LAT0, LON0).to_geodetic_array(x, y)
    with path.open("wb") as f:
        w = Writer(f, compression=CompressionType.ZSTD)
        w.start("", "handwritten")
        sid = 0 if schemaless else w.register_schema("foxglove.LocationFix", "jsonschema", b"{}")
        gps = w.register_channel("/gnss", "json", sid)
        cmp_sid = w.register_schema("weed.Compass", "jsonschema", b"{}")
        comp = w.register_channel("/compass", "json", cmp_sid)
        if mission_origin:
            mission = {"name": "field", "origin": {"lat": LAT0, "lon": LON0}, "routes": []}
            w.add_attachment(0, 0, "weed.mission", "application/json", json.dumps(mission).encode())
        for i in range(len(t)):
            t_ns = EPOCH_NS + round(t[i] * 1e9)
            stamp = {"sec": t_ns // 10**9, "nsec": t_ns % 10**9}
            fix = {"timestamp": stamp, "latitude": lat[i], "longitude": lon[i], "altitude": 0}
            w.add_message(gps, t_ns, json.dumps(fix).encode(), t_ns)
            if compass:
                yaw = 1.0 + 2.0 * math.pi * t[i] / 10.0  # spinning: one turn every 10 s
                msg = {"timestamp": stamp, "yaw_rad": math.remainder(yaw, 2 * math.pi)}
                w.add_message(comp, t_ns + 1000, json.dumps(msg).encode(), t_ns)
        w.finish()


@pytest.mark.parametrize("schemaless", [True, False])
def test_json_location_fix_log_uses_the_embedded_mission_origin(
    tmp_path: Path, schemaless: bool
) -> None:
    path = tmp_path / "json.mcap"
    _write_json(path, schemaless=schemaless, mission_origin=True, compass=False)
    run = read_run(path)
    _, x, y = _track()
    assert (run.info.origin_lat, run.info.origin_lon) == (LAT0, LON0)
    assert np.allclose(run.x_m, x, atol=1e-3) and np.allclose(run.y_m, y, atol=1e-3)
    assert np.allclose(run.gps_x_m, x, atol=1e-3)
    info = summarize_log(path)
    assert info["has_gps"] == (not schemaless) and info["has_mission"] and not info["has_pose"]


def test_compass_gives_yaw_interpolated_through_the_wrap(tmp_path: Path) -> None:
    path = tmp_path / "compass.mcap"
    _write_json(path, schemaless=False, mission_origin=False, compass=True)
    run = read_run(path)
    t, x, _ = _track()
    want = np.remainder(1.0 + 2.0 * np.pi * t / 10.0 + np.pi, 2 * np.pi) - np.pi
    err = np.remainder(run.yaw_rad - want + np.pi, 2 * np.pi) - np.pi
    assert np.max(np.abs(err)) < 1e-3
    assert np.allclose(run.x_m, x - x[0], atol=1e-3)  # no mission: origin at the first fix


def test_windowed_gps_only_read_keeps_the_first_fix_of_the_file_as_origin(tmp_path: Path) -> None:
    path = tmp_path / "robot.mcap"
    x, _ = _write_foxglove_sdk(path, with_heading=False)
    part = read_run(path, 10.0, 20.0)
    assert len(part.t_s) == 41 and part.t_s[0] == 10.0
    assert np.allclose(part.x_m, x[40:81] - x[0], atol=1e-3)


def test_course_over_ground_ignores_jitter_while_standing_still() -> None:
    rng = np.random.default_rng(1)
    x = np.concatenate([rng.normal(0, 0.1, 20), np.arange(1, 21, dtype=float)])
    y = np.concatenate([rng.normal(0, 0.1, 20), np.arange(1, 21, dtype=float)])
    yaw = course_over_ground(x, y, min_step_m=1.0)
    assert np.allclose(yaw[22:-1], math.pi / 4, atol=0.05)


def test_an_unchunked_log_is_read_through_the_linear_path(tmp_path: Path) -> None:
    path = tmp_path / "loose.mcap"
    with path.open("wb") as f:
        w = Writer(f, use_chunking=False)
        w.start()
        sid = w.register_schema("foxglove.LocationFix", "jsonschema", b"{}")
        cid = w.register_channel("/fix", "json", sid)
        for i in range(10):
            fix = {"latitude": LAT0 + i * 1e-5, "longitude": LON0}
            w.add_message(cid, i * 10**9, json.dumps(fix).encode(), i * 10**9)
        w.finish()
    run = read_run(path)
    assert len(run.t_s) == 10 and run.t_s[-1] == 9.0
    assert abs(run.y_m[-1] - 10.0127) < 1e-3  # 9e-5 deg of latitude north of the first fix


def test_a_foxglove_sdk_log_cut_short_keeps_its_complete_chunks(tmp_path: Path) -> None:
    # small chunks, then cut the file as a crash would (no summary, half a chunk at the end)
    path = tmp_path / "cut.mcap"
    write_sdk_fixes(path, 200)
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * 0.6)])
    run = read_run(path)
    assert 20 < len(run.t_s) < 200
    assert np.allclose(np.diff(run.t_s), 0.25)
    info = summarize_log(path)
    assert info["truncated"] and not info["indexed"] and info["library"].startswith("foxglove")
