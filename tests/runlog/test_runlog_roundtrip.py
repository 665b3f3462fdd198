"""Round trips through a real MCAP file: what the Recorder was told is what read_run returns."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from runlog_util import assert_same_run, write_synthetic

from weed_core.runlog import McapRecorder, read_run, topics
from weed_core.runlog.synthetic import synthetic_header, synthetic_run


def test_read_run_equals_from_memory_of_the_same_samples(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    want = write_synthetic(path, duration_s=90.0)
    got = read_run(path)
    assert len(got.t_s) == 901
    assert_same_run(got, want)
    assert got.info.summary == {"status": "completed", "reason": "", "sim_time_s": 90.0}
    assert got.info.mission is not None and got.info.mission["name"] == "synthetic square"
    assert got.info.robot_config is not None and got.info.robot_config["triangle_side_m"] == 0.4


def test_mcap_library_reads_every_message_in_order_with_sim_time(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    want = write_synthetic(path, duration_s=120.0)
    with path.open("rb") as f:
        reader = make_reader(f)
        ordered = [m.log_time for _, _, m in reader.iter_messages(log_time_order=True)]
        by_topic: dict[str, list[int]] = {}
        for _, channel, m in reader.iter_messages(log_time_order=False):
            by_topic.setdefault(channel.topic, []).append(m.log_time)
        summary = reader.get_summary()
    assert summary is not None and summary.statistics is not None
    assert summary.statistics.message_count == len(ordered)
    assert sum(map(len, by_topic.values())) == len(ordered)
    # simulation time in ns: the first message at 0, the last at the run's end, never wall time
    assert min(ordered) == 0 and max(ordered) == round(want.t_s[-1] * 1e9)
    assert ordered == sorted(ordered)
    # in file order each topic is in time order, and the chunks follow each other in time
    assert all(times == sorted(times) for times in by_topic.values())
    chunks = summary.chunk_indexes
    assert len(chunks) > 3
    assert all(a.message_end_time <= b.message_start_time for a, b in itertools.pairwise(chunks))


def test_chunks_are_zstd_and_about_256_kib(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    write_synthetic(path, duration_s=300.0)
    with path.open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    chunks = summary.chunk_indexes
    assert len(chunks) > 10
    assert {c.compression for c in chunks} == {"zstd"}
    # a chunk ends with the message that takes it to 256 KiB, less the messages that share the
    # next chunk's first instant (a state's topics: about 1.5 KiB)
    full = [c.uncompressed_size for c in chunks[:-1]]
    assert all(254 * 1024 <= s < 256 * 1024 + 4096 for s in full), full
    assert all(c.compressed_size < c.uncompressed_size / 3 for c in chunks[:-1])


def test_chunk_size_and_compression_are_settings(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    write_synthetic(path, duration_s=60.0, chunk_size=16 * 1024, compression="lz4")
    with path.open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    assert {c.compression for c in summary.chunk_indexes} == {"lz4"}
    assert max(c.uncompressed_size for c in summary.chunk_indexes) < 16 * 1024 + 4096
    assert len(read_run(path).t_s) == 601


def test_time_window_returns_only_that_window_and_reads_fewer_bytes(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "run.mcap"
    want = write_synthetic(path, duration_s=600.0)  # 34 chunks of about 18 s
    import weed_core.runlog.mcap_read as mr

    read_bytes = {"n": 0}
    original = mr.McapFile._read_at

    def counting(self: mr.McapFile, offset: int, n: int) -> bytes:
        read_bytes["n"] += n
        return original(self, offset, n)

    monkeypatch.setattr(mr.McapFile, "_read_at", counting)
    read_run(path)
    full_bytes = read_bytes["n"]
    read_bytes["n"] = 0
    part = read_run(path, 100.0, 110.0)
    window_bytes = read_bytes["n"]
    assert window_bytes < full_bytes / 5
    inside = (want.t_s >= 100.0) & (want.t_s <= 110.0)
    assert np.array_equal(np.round(part.t_s, 6), np.round(want.t_s[inside], 6))
    assert np.allclose(part.x_m, want.x_m[inside], atol=1e-4)
    assert np.all((part.gps_t_s >= 100.0) & (part.gps_t_s <= 110.0)) and len(part.gps_t_s) == 41
    assert np.all((part.sonar_t_s >= 100.0) & (part.sonar_t_s <= 110.0))
    # the route switched at 150 s: inside the window the status read from the start says 0
    assert set(part.route_index.tolist()) == {0}
    assert all(e["t_s"] >= 100.0 for e in part.events)


def test_status_carries_into_a_window_that_starts_after_the_change(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    want = write_synthetic(path, duration_s=300.0)
    part = read_run(path, 200.0, 201.0)
    assert set(part.route_index.tolist()) == {1}
    inside = (want.t_s >= 200.0) & (want.t_s <= 201.0)
    assert part.mode == [m for m, k in zip(want.mode, inside, strict=True) if k]


def test_non_finite_values_come_back_non_finite(tmp_path: Path) -> None:
    from dataclasses import replace

    from weed_core.sim.recorder import MemoryRecorder

    mem = MemoryRecorder()
    synthetic_run(mem, 2.0)
    path = tmp_path / "nan.mcap"
    with McapRecorder(path) as rec:  # type: ignore[arg-type]
        rec.begin(synthetic_header())
        for s in mem.states:
            rec.state(
                replace(
                    s,
                    est_x_m=float("nan"),
                    derate_factor=float("inf"),
                    est_yaw_rad=float("-inf"),
                    module_angles_rad=(float("inf"), 0.1, 0.2),
                )
            )
        rec.end({})
    run = read_run(path)
    assert np.all(np.isnan(run.est_x_m)) and np.all(np.isnan(run.est_yaw_rad))
    assert np.all(np.isnan(run.module_angles_rad[:, 0]))
    assert np.allclose(run.module_angles_rad[:, 1], 0.1)
    # JSON has no inf: it is written as null and read as NaN
    assert np.all(np.isnan(run.derate_factor))
    assert np.allclose(run.x_m, [s.x_m for s in mem.states], atol=1e-4)


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf")])
def test_every_topic_writes_a_non_finite_value_as_json_null(tmp_path: Path, bad: float) -> None:
    # The encoder checks a message's floats by their sum, not by scanning the text: a non-finite
    # value in any field of any topic must still come out as valid JSON with null there.
    import json

    from weed_core.sim.recorder import CompassReading, GpsFix, SonarReading

    path = tmp_path / "bad.mcap"
    with McapRecorder(path) as rec:
        rec.begin(synthetic_header())
        rec.gps(GpsFix(1.0, bad, 10.0, 0.0, 0.0, 2.0))
        rec.gps(GpsFix(1.25, 45.0, 10.0, 0.0, 0.0, bad))
        rec.compass(CompassReading(1.0, bad, 0.0))
        rec.compass(CompassReading(1.1, 0.3, bad))
        rec.sonar(SonarReading(1.0, 2, bad, 1.5))
        rec.sonar(SonarReading(1.1, 3, 0.2, bad))
        rec.end({})
    nulls = {}
    kinds = []
    with path.open("rb") as f:
        for _schema, channel, message in make_reader(f).iter_messages():
            if channel.topic in (topics.GPS, topics.COMPASS, topics.SONAR):
                data = json.loads(message.data)  # valid JSON: no bare nan or inf
                flat = json.dumps(data)
                nulls.setdefault(channel.topic, []).append(flat.count("null"))
                if channel.topic == topics.GPS:
                    kinds.append((data["position_covariance_type"], data["position_covariance"][0]))
    # latitude; a sigma not known is covariance type 0 (UNKNOWN) with zeros, never null
    assert nulls[topics.GPS] == [1, 0] and kinds == [(2, 4.0), (0, 0)]
    assert nulls[topics.COMPASS] == [2, 1]  # yaw and the heading made from it; the gyro rate
    assert nulls[topics.SONAR] == [1, 1]  # bearing; range


def test_writing_to_a_stream_and_the_topic_list(tmp_path: Path) -> None:
    path = tmp_path / "stream.mcap"
    with path.open("wb") as f:
        rec = McapRecorder(f)
        synthetic_run(rec, 5.0)
        assert not f.closed  # a stream we were given stays open
    with path.open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    got = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
    assert got == topics.TOPICS


def test_same_run_gives_the_same_bytes_whether_compressed_inline_or_off_thread(
    tmp_path: Path,
) -> None:
    a, b, c = (tmp_path / f"{n}.mcap" for n in "abc")
    write_synthetic(a, duration_s=60.0)
    write_synthetic(b, duration_s=60.0)
    write_synthetic(c, duration_s=60.0, background=False)
    assert a.read_bytes() == b.read_bytes() == c.read_bytes()
    d = tmp_path / "d.mcap"
    write_synthetic(d, duration_s=60.0, seed=1)
    assert d.read_bytes() != a.read_bytes()  # a different seed is a different run


def test_bad_settings_are_refused_before_a_file_is_created(tmp_path: Path) -> None:
    path = tmp_path / "never.mcap"
    with pytest.raises(ValueError, match="compression"):
        McapRecorder(path, compression="brotli")
    with pytest.raises(ValueError, match="chunk_size"):
        McapRecorder(path, chunk_size=10)
    with pytest.raises(TypeError, match="encoding"):
        McapRecorder(path, encoding="protobuf")  # type: ignore[call-arg]
    assert not path.exists()


def test_windows_know_the_status_at_their_start_without_reading_from_the_beginning(
    tmp_path: Path,
) -> None:
    path = tmp_path / "run.mcap"
    write_synthetic(path, duration_s=600.0)
    full = read_run(path)
    for start in (5.0, 185.0, 190.0, 301.3, 455.0, 590.0):
        part = read_run(path, start, start + 7.0)
        inside = (full.t_s >= start) & (full.t_s <= start + 7.0)
        assert np.array_equal(part.route_index, full.route_index[inside]), start
        assert part.mode == [m for m, k in zip(full.mode, inside, strict=True) if k], start
        assert (part.route_index >= 0).all()
