"""Logs we cannot place say what they hold: topics, schemas, encodings and counts.

The files are written by ``foxglove-sdk`` (protobuf well-known types) and by the ``mcap``
library's own writer, as other software writes them.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from weed_core.runlog import EmptyLogError, RunLogError, read_run
from weed_core.runlog.foreign import read_foreign


def _sdk_pose_log(path: Path) -> None:
    """A Foxglove SDK log of poses and log lines, without any GPS fix."""
    import foxglove
    from foxglove import channels as fc
    from foxglove import messages as fm

    ctx = foxglove.Context()
    writer = foxglove.open_mcap(str(path), context=ctx)
    pose = fm.Pose(position=fm.Vector3(x=1.0, y=2.0, z=0.0), orientation=fm.Quaternion(w=1.0))
    poses = fc.PoseInFrameChannel("/robot/pose_odom", context=ctx)
    logs = fc.LogChannel("/rosout_like", context=ctx)
    for i in range(3):
        poses.log(fm.PoseInFrame(frame_id="odom", pose=pose), log_time=10 + i)
    logs.log(fm.Log(message="hello", name="node"), log_time=11)
    writer.close()


def test_a_foxglove_log_without_fixes_lists_its_topics_and_schemas(tmp_path: Path) -> None:
    path = tmp_path / "poses.mcap"
    _sdk_pose_log(path)
    with pytest.raises(EmptyLogError) as err:
        read_run(path)
    text = err.value.problem
    assert text.startswith("no run in this log: no origin")
    assert "found: /robot/pose_odom (foxglove.PoseInFrame, protobuf, 3)" in text
    assert "/rosout_like (foxglove.Log, protobuf, 1)" in text
    assert "foxglove.LocationFix" in text  # what would have placed it


def test_a_plain_mcap_given_to_the_ros_reader_lists_what_it_holds(tmp_path: Path) -> None:
    from mcap.writer import Writer

    path = tmp_path / "other.mcap"
    with path.open("wb") as f:
        w = Writer(f)
        w.start()
        sid = w.register_schema("foo.Bar", "jsonschema", b"{}")
        cid = w.register_channel("/foo", "json", sid)
        raw = w.register_channel("/raw", "json", 0)
        w.add_message(cid, 1, b'{"a":1}', 1)
        w.add_message(raw, 2, b'{"b":2}', 2)
        w.finish()
    with pytest.raises(RunLogError) as err:
        read_foreign(path)
    assert "without ROS messages" in err.value.problem
    assert "found: /foo (foo.Bar, json, 1), /raw (no schema, json, 1)" in err.value.problem
    with pytest.raises(EmptyLogError, match=r"found: /foo \(foo\.Bar, json, 1\)"):
        read_run(path)
