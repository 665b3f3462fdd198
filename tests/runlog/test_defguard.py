"""Bag message definitions bounded before rosbags parses them (weed_core.runlog.foreign.defguard).

The bags are written by ``rosbags``' own writers (the drive of ``tests/rosbag_util.py``); the
hostile ones then get a definition ``rosbags`` would spend seconds to minutes on.
"""

from __future__ import annotations

import sqlite3
from pathlib import Path

import pytest

from tests import hostile_forge as forge
from tests.rosbag_util import drive_messages, write_ros1, write_rosbag2
from weed_core.runlog import LogTooLargeError
from weed_core.runlog.foreign import load_log
from weed_core.runlog.foreign.defguard import count_fields, ros1_definitions


def test_the_definitions_of_a_real_ros1_bag_are_read_and_pass(tmp_path: Path) -> None:
    path = tmp_path / "drive.bag"
    write_ros1(path, drive_messages(images=False))
    found = {typ: fields for _t, typ, _n, text in ros1_definitions(path, "drive.bag")
             for fields in [count_fields(text)]}  # fmt: skip
    assert "nav_msgs/Odometry" in found and 20 < found["nav_msgs/Odometry"] < 200
    assert len(load_log(path, shown="drive.bag").t_s) > 0


def test_a_ros1_definition_of_60000_fields_is_refused_before_rosbags_parses_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "wide.bag"
    forge.ros1_wide_definition(path)
    import rosbags.highlevel

    def never(*_a: object, **_k: object) -> None:
        raise AssertionError("rosbags was handed the bag")

    monkeypatch.setattr(rosbags.highlevel, "AnyReader", never)
    with pytest.raises(LogTooLargeError, match="topic /wide"):
        load_log(path, shown="wide.bag")


def test_a_rosbag2_stored_definition_of_too_many_fields_is_refused(tmp_path: Path) -> None:
    folder = write_rosbag2(tmp_path / "bag", drive_messages(images=False))
    (db,) = folder.glob("*.db3")
    con = sqlite3.connect(db)
    wide = "\n".join(f"float64 f{i}" for i in range(5000))
    con.execute(
        "UPDATE message_definitions SET encoded_message_definition = ?, encoding = 'ros2msg'"
        " WHERE topic_type = 'nav_msgs/msg/Odometry'",
        (wide,),
    )
    con.commit()
    con.close()
    with pytest.raises(LogTooLargeError, match=r"nav_msgs/msg/Odometry.* is 5000 fields"):
        _read(folder)


def _read(folder: Path) -> None:
    from weed_core.runlog.foreign.sources import rosbags_log

    rosbags_log(folder, "bag", {}, "rosbag2-sqlite")
