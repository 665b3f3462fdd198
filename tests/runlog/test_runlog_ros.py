"""ROS logs written by the ROS tools' libraries read back as runs, positions checked numerically."""

# yaw tolerance 1e-5 rad: the log's frame is centred on its first fix, 14 m from ORIGIN, and the
# meridians of the two frames differ by about 2e-6 rad there

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from tests.rosbag_util import (
    ORIGIN,
    drive_messages,
    track_error_m,
    truth_latlon,
    write_mcap_ros2,
    write_ros1,
    write_rosbag2,
    zip_folder,
)
from weed_core.runlog import RunLogError, read_run
from weed_core.runlog.foreign import (
    convert_log,
    detect,
    load_log,
    parse_topic_choice,
    read_foreign,
)
from weed_core.runlog.foreign.kinds import TopicChoiceError


def _check_drive(data: object, *, states: int = 601) -> None:
    assert len(data.t_s) == states  # type: ignore[attr-defined]
    assert track_error_m(data) < 1e-3
    assert data.t_s[0] == 0.0 and data.t_s[-1] == pytest.approx(60.0)  # type: ignore[attr-defined]
    # the origin is the first fix, which is where the robot started
    lat, lon = truth_latlon(0.0)
    assert data.info.origin_lat == pytest.approx(lat, abs=1e-10)  # type: ignore[attr-defined]
    assert data.info.origin_lon == pytest.approx(lon, abs=1e-10)  # type: ignore[attr-defined]


def test_ros2_mcap_odometry_anchored_by_gps_gives_the_true_track(tmp_path: Path) -> None:
    path = tmp_path / "drive.mcap"
    write_mcap_ros2(path, drive_messages())
    assert detect(path) == "ros2-mcap"
    data = load_log(path)
    _check_drive(data)
    # yaw: 30 deg for the first leg, 120 deg for the last, in ENU
    assert data.yaw_rad[100] == pytest.approx(math.radians(30), abs=1e-5)
    assert data.yaw_rad[-1] == pytest.approx(math.radians(120), abs=1e-5)
    assert len(data.gps_t_s) == 13 and len(data.sonar_t_s) == 121
    assert np.isnan(data.sonar_range_m[1]) and data.sonar_range_m[0] == pytest.approx(2.5)
    assert len(data.frame_t_s) == 6 and data.frame_t_s[0] == pytest.approx(5.0)
    assert data.gps_sigma_m[0] == pytest.approx(2.0)


def test_converted_ros2_mcap_reads_back_as_one_of_our_logs(tmp_path: Path) -> None:
    src, dest = tmp_path / "drive.mcap", tmp_path / "run.mcap"
    write_mcap_ros2(src, drive_messages())
    notes = convert_log(src, dest)
    assert notes.anchor["how"] == "gps" and notes.anchor["rotation_deg"] == pytest.approx(30.0)
    assert notes.chosen["pose"] == ["/odom"] and notes.chosen["gps"] == ["/gps/fix"]
    assert detect(dest) == "mcap"
    data = read_run(dest)
    assert track_error_m(data) < 1e-3  # the writer keeps 0.1 mm
    assert data.info.seed is None and data.info.source == "ros2-mcap"
    assert data.events[0]["kind"] == "mission_start" and "/odom" in data.events[0]["message"]
    assert len(data.compass_t_s) == 601


def test_rosbag2_sqlite_zip_of_the_bag_folder(tmp_path: Path) -> None:
    bag = write_rosbag2(tmp_path / "run_2026", drive_messages())
    z = zip_folder(bag, tmp_path / "run.zip")
    assert detect(z) == "zip"
    _check_drive(load_log(z))


def test_rosbag2_db3_with_its_metadata_yaml(tmp_path: Path) -> None:
    bag = write_rosbag2(tmp_path / "bag", drive_messages())
    db3 = next(bag.glob("*.db3"))
    assert detect(db3) == "sqlite"
    _check_drive(load_log(db3, metadata_yaml=(bag / "metadata.yaml").read_text()))
    with pytest.raises(RunLogError, match=r"needs its metadata\.yaml"):
        load_log(db3)


def test_rosbag2_with_mcap_storage_in_a_zip(tmp_path: Path) -> None:
    bag = write_rosbag2(tmp_path / "bag", drive_messages(), storage="mcap")
    _check_drive(load_log(zip_folder(bag, tmp_path / "bag.zip")))


def test_ros1_bag(tmp_path: Path) -> None:
    path = tmp_path / "drive.bag"
    write_ros1(path, drive_messages())
    assert detect(path) == "ros1-bag"
    data = load_log(path)
    _check_drive(data)
    assert len(data.compass_t_s) == 601


def test_sparse_gps_one_fix_a_minute_still_anchors_the_odometry(tmp_path: Path) -> None:
    path = tmp_path / "sparse.mcap"
    # three fixes (0, 25, 50 s): far enough apart to fix the odometry's rotation
    write_mcap_ros2(path, drive_messages(gps_every_s=25.0))
    data = load_log(path)
    assert len(data.gps_t_s) == 3
    assert track_error_m(data) < 1e-3


def test_one_fix_and_the_imu_give_the_rotation(tmp_path: Path) -> None:
    path = tmp_path / "onefix.mcap"
    write_mcap_ros2(path, drive_messages(gps_every_s=100.0))  # only the fix at t = 0
    track, _ = read_foreign(path)
    assert track.anchor.how == "gps+imu"
    assert math.degrees(track.anchor.rotation_rad) == pytest.approx(30.0, abs=1e-6)
    assert track_error_m(load_log(path)) < 1e-3


def test_gps_only_log_is_the_fixes_with_imu_yaw(tmp_path: Path) -> None:
    path = tmp_path / "gps.mcap"
    msgs = (m for m in drive_messages(gps_every_s=1.0) if m[0] != "/odom")
    write_mcap_ros2(path, msgs)
    data = load_log(path)
    assert len(data.t_s) == 61
    assert track_error_m(data) < 1e-6
    assert data.yaw_rad[10] == pytest.approx(math.radians(30), abs=1e-5)


def test_topic_choice_overrides_the_type_based_pick(tmp_path: Path) -> None:
    path = tmp_path / "two.mcap"
    second = []
    for topic, typ, t, m in drive_messages():
        second.append((topic, typ, t, m))
        if topic == "/gps/fix":  # a second receiver 100 m north, with more fixes than the first
            lat, lon = m["latitude"] + 100 / 111_000, m["longitude"]
            for k in range(3):
                second.append(("/gps2/fix", typ, t + k, {**m, "latitude": lat, "longitude": lon}))
    write_mcap_ros2(path, iter(second))
    picked = load_log(path)  # the busiest NavSatFix topic: /gps2/fix
    chosen = load_log(path, topics=parse_topic_choice("gps=/gps/fix"))
    assert track_error_m(chosen) < 1e-3
    assert track_error_m(picked) > 50.0
    with pytest.raises(RunLogError, match=r"no topic '/nope' for gps \(topics: .*/gps/fix"):
        load_log(path, topics={"gps": "/nope"})
    with pytest.raises(RunLogError, match=r"'/odom' for gps is nav_msgs/msg/Odometry"):
        load_log(path, topics={"gps": "/odom"})


def test_topic_choice_text_is_checked() -> None:
    assert parse_topic_choice("gps=/fix, pose=/odom") == {"gps": "/fix", "pose": "/odom"}
    with pytest.raises(TopicChoiceError, match="unknown role 'wheel'"):
        parse_topic_choice("wheel=/x")
    with pytest.raises(TopicChoiceError, match="write ROLE=TOPIC"):
        parse_topic_choice("/fix")


def test_log_without_positions_says_what_it_found_and_what_is_missing(tmp_path: Path) -> None:
    path = tmp_path / "imu.mcap"
    write_mcap_ros2(path, (m for m in drive_messages() if m[0] in ("/imu/data", "/sonar/front")))
    with pytest.raises(RunLogError) as err:
        load_log(path)
    text = err.value.problem
    assert "sensor_msgs/msg/NavSatFix" in text and "nav_msgs/msg/Odometry" in text
    assert "/imu/data (sensor_msgs/msg/Imu, 601)" in text and "/sonar/front" in text
    assert str(tmp_path) not in text


def test_odometry_without_gps_needs_an_origin(tmp_path: Path) -> None:
    path = tmp_path / "odom.mcap"
    write_mcap_ros2(path, (m for m in drive_messages() if m[0] == "/odom"))
    with pytest.raises(RunLogError, match="no GPS fix"):
        load_log(path)
    data = load_log(path, origin=ORIGIN)  # the mission's origin: odom taken as ENU there
    assert data.x_m[0] == 0.0 and data.x_m[300] == pytest.approx(30.0)


def test_a_bag_compressed_in_a_format_not_read_is_refused_with_the_fix(tmp_path: Path) -> None:
    # zstd file compression is read (test_runlog_bags); a mode without its format is not
    bag = write_rosbag2(tmp_path / "bag", drive_messages())
    meta = bag / "metadata.yaml"
    meta.write_text(meta.read_text().replace("compression_mode: ''", "compression_mode: FILE"))
    with pytest.raises(RunLogError, match="ros2 bag decompress"):
        load_log(zip_folder(bag, tmp_path / "bag.zip"))


def test_not_a_log(tmp_path: Path) -> None:
    path = tmp_path / "x.txt"
    path.write_text("hello")
    with pytest.raises(RunLogError, match="not a log this reader knows"):
        load_log(path)


def _as_tf(msgs: object) -> object:
    """Turn the drive's odometry into TF (odom -> base_link) and PoseStamped messages."""
    for topic, typ, t, m in msgs:  # type: ignore[attr-defined]
        if topic != "/odom":
            yield topic, typ, t, m
            continue
        p = m["pose"]["pose"]
        tr = {
            "header": m["header"],
            "child_frame_id": "base_link",
            "transform": {"translation": p["position"], "rotation": p["orientation"]},
        }
        other = {**tr, "header": {**m["header"], "frame_id": "map"}}  # a second, unused tree
        yield "/tf", "tf2_msgs/msg/TFMessage", t, {"transforms": [other, tr]}


def test_tf_odom_to_base_link_gives_the_track_when_there_is_no_odometry_topic(
    tmp_path: Path,
) -> None:
    path = tmp_path / "tf.mcap"
    write_mcap_ros2(path, _as_tf(drive_messages()))  # type: ignore[arg-type]
    data = load_log(path)
    assert len(data.t_s) == 601 and track_error_m(data) < 1e-3


def test_pose_stamped_topic(tmp_path: Path) -> None:
    path = tmp_path / "pose.mcap"
    msgs = (
        (
            "/pose",
            "geometry_msgs/msg/PoseStamped",
            t,
            {"header": m["header"], "pose": m["pose"]["pose"]},
        )
        if topic == "/odom"
        else (topic, typ, t, m)
        for topic, typ, t, m in drive_messages()
    )
    write_mcap_ros2(path, msgs)
    _, got = read_foreign(path)
    assert got.chosen["pose"] == ["/pose"]
    assert track_error_m(load_log(path)) < 1e-3


def test_a_compressed_ros1_bag_reads_and_an_lz4_bomb_in_one_is_stopped(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from rosbags.rosbag1 import Writer

    from weed_core.runlog.foreign import sources

    path = tmp_path / "lz4.bag"
    write_ros1(path, drive_messages(), compression=Writer.CompressionFormat.LZ4)
    assert track_error_m(load_log(path)) < 1e-3
    bomb = tmp_path / "bomb.bag"
    big = {"header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": "c"}, "format": "jpeg"}
    msgs = [("/img", "sensor_msgs/msg/CompressedImage", 10**18, {**big, "data": bytes(4 * 2**20)})]
    write_ros1(bomb, iter(msgs), compression=Writer.CompressionFormat.LZ4)
    assert bomb.stat().st_size < 100_000
    monkeypatch.setattr(sources, "MAX_ROS1_CHUNK_BYTES", 2**20)
    with pytest.raises(RunLogError, match=r"inflates to more than 1048576 bytes"):
        load_log(bomb)


def test_decoding_stops_at_the_message_and_cpu_caps(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from weed_core.runlog import LogTooLargeError
    from weed_core.runlog.foreign import sources

    path = tmp_path / "drive.mcap"
    write_mcap_ros2(path, drive_messages())
    monkeypatch.setattr(sources, "MAX_MESSAGES", 1000)
    with pytest.raises(LogTooLargeError, match="1001 messages, over the limit of 1000"):
        load_log(path)
    monkeypatch.setattr(sources, "MAX_MESSAGES", 10**7)
    monkeypatch.setattr(sources, "MAX_CPU_S", -1)  # any CPU time at all is over
    big = tmp_path / "big.mcap"
    write_mcap_ros2(big, drive_messages(duration_s=250.0))  # 5,500 messages: past one check
    with pytest.raises(LogTooLargeError, match="CPU seconds"):
        load_log(big)


def test_odometry_drift_is_taken_out_by_the_fixes(tmp_path: Path) -> None:
    path = tmp_path / "drift.mcap"
    write_mcap_ros2(path, drive_messages(odom_scale=1.04))  # wheels 4 % too large: 2 m by the end
    track, _ = read_foreign(path)
    a = track.anchor
    assert a.drift_window_s == 30.0 and a.rms_rigid_m > 0.3
    assert a.rms_m < a.rms_rigid_m / 2
    corrected = track_error_m(load_log(path))
    from tests.rosbag_util import truth
    from weed_core.geo import LocalFrame
    from weed_core.runlog.foreign.fuse import fuse
    from weed_core.runlog.foreign.sources import ros2_mcap

    rigid = fuse(str(path), ros2_mcap(str(path), {}, 2**32), drift_window_s=0)
    lat, lon = rigid.frame.to_geodetic_array(rigid.x_m, rigid.y_m)
    x, y = LocalFrame(*ORIGIN).to_local_array(lat, lon)
    want = np.array([truth(t)[:2] for t in rigid.t_s])
    rigid_err = float(np.max(np.hypot(x - want[:, 0], y - want[:, 1])))
    assert rigid_err > 0.8 and corrected < rigid_err / 2
