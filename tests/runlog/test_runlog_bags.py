"""rosbag2 folders as ROS users have them: split, recorded before Iron, compressed, half broken.

The bags are written by ``rosbags.rosbag2.Writer`` (split by several writers, one file each, as
``--max-bag-duration`` splits) or taken from rosbag2's own test data (``tests/data/logs``,
``SOURCES.md``); positions are checked against the drive's truth.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from tests.rosbag_util import (
    T0_NS,
    _Serialiser,
    as_humble_sqlite,
    drive_messages,
    track_error_m,
    write_rosbag2,
    write_rosbag2_compressed,
    write_rosbag2_split,
    zip_folder,
)
from weed_core.runlog import RunLogError
from weed_core.runlog.foreign import convert_log, load_log, read_foreign
from weed_core.runlog.foreign.typestores import NEWEST_LTS, TypestoreChoiceError

CORPUS = Path(__file__).parent.parent / "data" / "logs" / "rosbag2"


def _replay(path: Path, typestore: str | None = None) -> object:
    from app.commands.replay import load_any_log

    return load_any_log(path, None, typestore)


@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
def test_a_split_bag_is_read_from_every_file_in_order(tmp_path: Path, storage: str) -> None:
    cuts = [T0_NS + 20 * 10**9, T0_NS + 40 * 10**9]  # three files of 20 s
    bag = write_rosbag2_split(tmp_path / "drive", drive_messages(), cuts, storage)
    assert len(list(bag.glob("drive_*"))) == 3
    for data in (load_log(zip_folder(bag, tmp_path / "drive.zip")), _replay(bag)):
        assert len(data.t_s) == 601 and len(data.gps_t_s) == 13  # type: ignore[attr-defined]
        assert data.t_s[-1] == pytest.approx(60.0)  # type: ignore[attr-defined]
        assert track_error_m(data) < 1e-3


def test_rosbag2s_own_split_bags_count_every_file(tmp_path: Path) -> None:
    # wbag: five files, 804 messages on AAA; the first file alone holds 174 of them
    for folder in ("wbag-mcap", "wbag-sqlite"):
        for path in (CORPUS / folder, zip_folder(CORPUS / folder, tmp_path / f"{folder}.zip")):
            with pytest.raises(RunLogError) as err:
                load_log(path)
            assert "AAA (std_msgs/msg/String, 804)" in err.value.problem
            assert "HHH (std_msgs/msg/String, 726)" in err.value.problem
            assert "missing" not in err.value.problem


def test_a_db3_of_a_split_bag_is_read_with_its_folder_by_replay(tmp_path: Path) -> None:
    bag = write_rosbag2_split(tmp_path / "b", drive_messages(), [T0_NS + 30 * 10**9])
    data = _replay(bag / "b_0.db3")
    assert len(data.gps_t_s) == 13 and track_error_m(data) < 1e-3  # type: ignore[attr-defined]
    m = write_rosbag2_split(tmp_path / "m", drive_messages(), [T0_NS + 30 * 10**9], "mcap")
    assert len(_replay(m / "m_1.mcap").gps_t_s) == 13  # type: ignore[attr-defined]
    # uploaded alone with its metadata, it cannot be whole: say so
    with pytest.raises(RunLogError, match=r"lists 2 files \(b_0\.db3, b_1\.db3\).*zip"):
        load_log(bag / "b_0.db3", metadata_yaml=(bag / "metadata.yaml").read_text())


def test_a_missing_file_of_a_split_bag_is_named(tmp_path: Path) -> None:
    bag = write_rosbag2_split(tmp_path / "b", drive_messages(), [T0_NS + 30 * 10**9], "mcap")
    (bag / "b_1.mcap").unlink()
    with pytest.raises(RunLogError, match=r"lists 2 files and b_1\.mcap is missing"):
        load_log(zip_folder(bag, tmp_path / "b.zip"))


def test_a_humble_bag_without_definitions_reads_with_the_newest_lts_and_says_so(
    tmp_path: Path,
) -> None:
    bag = as_humble_sqlite(write_rosbag2(tmp_path / "humble", drive_messages()))
    z = zip_folder(bag, tmp_path / "humble.zip")
    notes = convert_log(z, tmp_path / "run.mcap")
    assert notes.typestore == NEWEST_LTS == "ros2_lyrical"
    assert any("no message definitions" in n and NEWEST_LTS in n for n in notes.notes)
    _, got = read_foreign(z)
    assert len(got.gps) == 13 and track_error_m(load_log(z)) < 1e-3
    # Lyrical's sensor_msgs/Range has a field Humble's lacks: those messages are skipped, noted
    assert got.ranges == [] and any("/sonar/front" in n and "121 of 121" in n for n in got.notes)


def test_the_user_or_the_metadata_picks_the_typestore(tmp_path: Path) -> None:
    bag = as_humble_sqlite(write_rosbag2(tmp_path / "humble", drive_messages()))
    _, got = read_foreign(bag, typestore="humble")
    assert got.typestore == "ros2_humble" and len(got.ranges) == 121
    assert got.ranges[0][2] == pytest.approx(2.5)
    data = _replay(bag, "ros2_humble")
    assert len(data.sonar_t_s) == 121 and track_error_m(data) < 1e-3  # type: ignore[attr-defined]
    named = as_humble_sqlite(write_rosbag2(tmp_path / "named", drive_messages()), "humble")
    _, got = read_foreign(named)
    assert got.typestore == "ros2_humble" and len(got.ranges) == 121
    assert any("the distro its metadata.yaml names" in n for n in got.notes)
    with pytest.raises(TypestoreChoiceError, match="'ros2_rolling' is not a ROS 2 distro"):
        read_foreign(bag, typestore="ros2_rolling")


def test_a_public_pre_iron_bag_reads_without_definitions(tmp_path: Path) -> None:
    _, got = _strings(CORPUS / "wbag-sqlite")
    assert got.typestore == NEWEST_LTS


def _strings(path: Path) -> tuple[object, object]:
    """Read a bag of strings only (no positions): the collected topics, without the track."""
    from weed_core.runlog.foreign import rosbag2

    got = rosbag2.read_folder(path.name, path, {}, 2**32, path.parent / "unused")
    return None, got


def _broken_camera(msgs: object) -> object:
    """The drive with its camera's messages cut short (a recorder killed mid-write)."""
    ser = _Serialiser()
    for topic, typ, t, m in msgs:  # type: ignore[attr-defined]
        yield topic, typ, t, m
        if topic == "/camera/image/compressed":
            yield "/camera/bad", typ, t, ser.cdr(typ, m)[:12]


def test_an_undecodable_topic_is_skipped_with_a_note(tmp_path: Path) -> None:
    from rosbags.rosbag2 import Writer

    ser = _Serialiser()
    conns: dict[str, object] = {}
    folder = tmp_path / "bag"
    with Writer(folder, version=8) as w:
        for topic, typ, t_ns, msg in _broken_camera(drive_messages()):  # type: ignore[attr-defined]
            if topic not in conns:
                conns[topic] = w.add_connection(topic, typ, typestore=ser.ts)
            raw = msg if isinstance(msg, bytes) else ser.cdr(typ, msg)
            w.write(conns[topic], t_ns, raw)  # type: ignore[arg-type]
    notes = convert_log(zip_folder(folder, tmp_path / "bag.zip"), tmp_path / "run.mcap")
    assert notes.counts["gps"] == 13 and notes.counts["images"] == 6
    (bad,) = [n for n in notes.notes if "/camera/bad" in n]
    assert "6 of 6 messages could not be read" in bad and "CompressedImage" in bad


def test_rosbag2s_service_event_bag_reads_its_topics_and_notes_the_rest(tmp_path: Path) -> None:
    for folder in ("service-events-sqlite", "service-events-mcap"):
        _, got = _strings(CORPUS / folder)
        assert got.topics["/test_service1/_service_event"] == (  # type: ignore[attr-defined]
            "test_msgs/srv/BasicTypes_Event",
            4,
        )
        (note,) = got.notes  # type: ignore[attr-defined]
        assert note.startswith("not read (no role takes their type): /events/write_split")


@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
def test_a_zstd_file_compressed_bag_reads_the_same_by_upload_and_replay(
    tmp_path: Path, storage: str
) -> None:
    bag = write_rosbag2_compressed(tmp_path / "comp", drive_messages(), storage)
    assert [p.suffix for p in bag.glob("comp.*")] == [".zstd"]
    for data in (load_log(zip_folder(bag, tmp_path / "c.zip")), _replay(bag)):
        assert len(data.t_s) == 601 and track_error_m(data) < 1e-3  # type: ignore[attr-defined]


def test_a_compressed_bag_inflating_past_the_caps_is_stopped(tmp_path: Path) -> None:
    from rosbags.rosbag2 import CompressionFormat, CompressionMode, Writer

    from weed_core.runlog import LogTooLargeError

    bag = write_rosbag2_compressed(tmp_path / "comp", drive_messages())
    with pytest.raises(LogTooLargeError, match="the bag's inflated files"):
        load_log(bag, max_bytes=50_000)
    # 8 MiB of zeros in one picture: the file inflates more than 200 times its size
    w = Writer(tmp_path / "bomb", version=8)
    w.set_compression(CompressionMode.FILE, CompressionFormat.ZSTD)
    ser = _Serialiser()
    typ = "sensor_msgs/msg/CompressedImage"
    img = {"header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": "c"}, "format": "jpeg"}
    with w:
        conn = w.add_connection("/img", typ, typestore=ser.ts)
        w.write(conn, 1, ser.cdr(typ, {**img, "data": bytes(8 * 2**20)}))
    (stored,) = (tmp_path / "bomb").glob("*.zstd")
    assert stored.stat().st_size < 20_000
    with pytest.raises(RunLogError, match=r"inflates more than 200 times .*zstd bomb"):
        load_log(tmp_path / "bomb")


def test_message_compression_is_refused_with_the_fix(tmp_path: Path) -> None:
    bag = write_rosbag2(tmp_path / "bag", drive_messages())
    meta = bag / "metadata.yaml"
    meta.write_text(meta.read_text().replace("compression_mode: ''", "compression_mode: MESSAGE"))
    for path in (zip_folder(bag, tmp_path / "bag.zip"), bag):
        with pytest.raises(RunLogError, match=r"MESSAGE.*ros2 bag decompress"):
            load_log(path)


def test_replay_cli_takes_the_typestore_option(tmp_path: Path) -> None:
    from app.commands import replay

    parser = argparse.ArgumentParser()
    replay.register(parser.add_subparsers())
    args = parser.parse_args(["replay", str(tmp_path), "--typestore", "ros2_humble"])
    assert args.typestore == "ros2_humble"


@pytest.mark.slow
@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
def test_robot_localizations_gps_drive_split_in_two_keeps_all_989_fixes(
    tmp_path: Path, storage: str
) -> None:
    from rosbags.convert import convert
    from rosbags.highlevel import AnyReader

    from tests.rosbag_util import resplit_rosbag2

    ros1 = CORPUS.parent / "robot_localization" / "test1.bag"
    whole = tmp_path / "whole"  # rosbags' own converter: ROS 1 -> rosbag2, one file
    convert([ros1], whole, "sqlite3", 8, None, "file", None, None, [], [], [], [])
    with AnyReader([whole]) as r:
        mid = (r.start_time + r.end_time) // 2
    split = resplit_rosbag2(whole, tmp_path / "split", [mid], storage)
    assert len(list(split.glob("split_*"))) == 2
    want, got = load_log(ros1), load_log(zip_folder(split, tmp_path / "split.zip"))
    assert len(got.gps_t_s) == 989 and len(got.t_s) == len(want.t_s) == 3952
    # the whole drive, to the end: the same track as the ROS 1 bag's, point for point
    assert got.x_m[-1] == pytest.approx(want.x_m[-1], abs=1e-6)
    assert got.y_m[-1] == pytest.approx(want.y_m[-1], abs=1e-6)
    assert abs(got.x_m - want.x_m).max() < 1e-6 and abs(got.y_m - want.y_m).max() < 1e-6
    assert got.gps_t_s[-1] == pytest.approx(want.gps_t_s[-1], abs=1e-9)


def test_a_ros2_mcap_with_empty_schemas_is_decoded_with_a_typestore(tmp_path: Path) -> None:
    from mcap.writer import Writer

    ser = _Serialiser()
    path = tmp_path / "bare.mcap"
    with path.open("wb") as f:
        w = Writer(f)
        w.start(profile="ros2")
        ids: dict[str, int] = {}
        for topic, typ, t_ns, msg in drive_messages():
            if topic not in ids:  # a recorder that stored the type names but no definitions
                sid = w.register_schema(typ, "ros2msg", b"")
                ids[topic] = w.register_channel(topic, "cdr", sid)
            w.add_message(ids[topic], t_ns, ser.cdr(typ, msg), t_ns)
        w.finish()
    _, got = read_foreign(path, typestore="ros2_humble")
    assert got.typestore == "ros2_humble" and len(got.ranges) == 121
    assert any("taken from the ros2_humble typestore" in n for n in got.notes)
    assert track_error_m(load_log(path, typestore="ros2_humble")) < 1e-3


def test_a_log_whose_fixes_cannot_be_decoded_says_so_in_its_refusal(tmp_path: Path) -> None:
    bag = as_humble_sqlite(
        write_rosbag2(tmp_path / "b", (m for m in drive_messages() if m[0] == "/sonar/front"))
    )
    with pytest.raises(RunLogError) as err:  # Lyrical's Range does not decode Humble's
        load_log(bag, origin=(51.18, -2.03))
    text = err.value.problem
    assert "/sonar/front (sensor_msgs/msg/Range, 121)" in text
    assert "messages that could not be read: /sonar/front: 121 (at " in text
