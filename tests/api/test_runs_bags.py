"""Split, pre-Iron and foreign bags uploaded to POST /api/runs/import over real HTTP.

Bags written by ``rosbags``' writers (``tests/rosbag_util.py``) or taken from the ROS tools' own
test data (``tests/data/logs/SOURCES.md``); the stored run is downloaded back as MCAP and read
with the ``mcap`` library.
"""

from __future__ import annotations

import json
from pathlib import Path

import httpx
import jsonschema
import pytest
from api_server import Server
from mcap.reader import make_reader

from tests.cli_run import weed
from tests.rosbag_util import (
    T0_NS,
    as_humble_sqlite,
    drive_messages,
    track_error_m,
    write_rosbag2,
    write_rosbag2_compressed,
    write_rosbag2_split,
    zip_folder,
)
from weed_core.runlog import read_run

LOGS = Path(__file__).parent.parent / "data" / "logs"


def _upload(client: httpx.Client, path: Path, **fields: str) -> httpx.Response:
    return client.post(
        "/api/runs/import", files={"file": (path.name, path.read_bytes())}, data=fields
    )


def _stored(server: Server, run_id: str) -> Path:
    return server.data_dir / "runs" / f"{run_id}.mcap"


def test_a_split_mcap_bag_upload_imports_every_file(
    server: Server, client: httpx.Client, tmp_path: Path
) -> None:
    cuts = [T0_NS + 20 * 10**9, T0_NS + 40 * 10**9]
    bag = write_rosbag2_split(tmp_path / "drive", drive_messages(), cuts, "mcap")
    r = _upload(client, zip_folder(bag, tmp_path / "drive.zip"))
    assert r.status_code == 201, r.text
    run = r.json()
    assert run["import"]["counts"]["gps"] == 13 and run["import"]["counts"]["states"] == 601
    assert run["import"]["topics"]["/odom"] == {"type": "nav_msgs/msg/Odometry", "count": 601}
    assert run["sim_time_s"] == pytest.approx(60.0)
    assert track_error_m(read_run(_stored(server, run["id"]))) < 1e-3


def test_a_humble_bag_upload_says_which_typestore_decoded_it(
    client: httpx.Client, tmp_path: Path
) -> None:
    bag = as_humble_sqlite(write_rosbag2(tmp_path / "humble", drive_messages()))
    z = zip_folder(bag, tmp_path / "humble.zip")
    r = _upload(client, z)
    assert r.status_code == 201, r.text
    notes = r.json()["import"]
    assert notes["typestore"] == "ros2_lyrical" and notes["counts"]["ranges"] == 0
    assert any("ros2_lyrical typestore" in n for n in notes["notes"])
    assert any(n.startswith("topic /sonar/front") for n in notes["notes"])
    r = _upload(client, z, typestore="ros2_humble")
    assert r.status_code == 201, r.text
    notes = r.json()["import"]
    assert notes["typestore"] == "ros2_humble" and notes["counts"]["ranges"] == 121
    assert any("ros2_humble typestore (as asked)" in n for n in notes["notes"])
    r = _upload(client, z, typestore="ros2_rolling")
    assert r.status_code == 422
    problem = r.json()["detail"]["problems"][0]
    assert problem["field"] == "typestore" and "ros2_humble" in problem["message"]


def test_a_compressed_bag_upload_is_read(client: httpx.Client, tmp_path: Path) -> None:
    bag = write_rosbag2_compressed(tmp_path / "comp", drive_messages())
    r = _upload(client, zip_folder(bag, tmp_path / "comp.zip"))
    assert r.status_code == 201, r.text
    assert r.json()["import"]["counts"]["gps"] == 13


def test_rosbag2s_five_file_bag_is_refused_with_all_its_counts(
    client: httpx.Client, tmp_path: Path
) -> None:
    r = _upload(client, zip_folder(LOGS / "rosbag2" / "wbag-sqlite", tmp_path / "wbag.zip"))
    assert r.status_code == 422
    message = r.json()["detail"]["message"]
    assert "no positions" in message and "AAA (std_msgs/msg/String, 804)" in message


def test_a_non_ros_mcap_upload_lists_its_topics(client: httpx.Client, tmp_path: Path) -> None:
    from mcap.writer import Writer

    path = tmp_path / "other.mcap"
    with path.open("wb") as f:
        w = Writer(f)
        w.start()
        cid = w.register_channel("/foo", "json", w.register_schema("foo.Bar", "jsonschema", b"{}"))
        w.add_message(cid, 1, b'{"a":1}', 1)
        w.finish()
    r = _upload(client, path)
    assert r.status_code == 422
    assert "no origin" in r.text and "found: /foo (foo.Bar, json, 1)" in r.text


@pytest.mark.slow
def test_the_served_log_of_robot_localizations_test1_bag_is_valid(
    client: httpx.Client, tmp_path: Path
) -> None:
    r = _upload(client, LOGS / "robot_localization" / "test1.bag")
    assert r.status_code == 201, r.text
    log = client.get(f"/api/runs/{r.json()['id']}/log.mcap")
    assert log.status_code == 200
    path = tmp_path / "log.mcap"
    path.write_bytes(log.content)
    validators: dict[int, jsonschema.protocols.Validator] = {}
    counts: dict[str, int] = {}
    with path.open("rb") as f:
        for schema, channel, message in make_reader(f).iter_messages(log_time_order=False):
            assert schema is not None
            if schema.id not in validators:
                validators[schema.id] = jsonschema.Draft202012Validator(json.loads(schema.data))
            validators[schema.id].validate(json.loads(message.data))
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
    assert counts["/gps/fix"] == 989 and counts["/robot/pose"] == 3952
    assert "/robot/pose_estimate" not in counts


@pytest.mark.slow
def test_weed_replay_exports_a_split_and_a_compressed_bag_folder(tmp_path: Path) -> None:
    split = write_rosbag2_split(tmp_path / "split", drive_messages(), [T0_NS + 30 * 10**9])
    comp = write_rosbag2_compressed(tmp_path / "comp", drive_messages())
    for folder in (split, comp):
        out = tmp_path / f"{folder.name}.viser"
        done = weed("replay", folder, "--export", out, timeout=120)
        assert done.returncode == 0, done.stderr
        assert out.stat().st_size > 1000
    done = weed("replay", LOGS / "rosbag2" / "wbag-sqlite", "--export", tmp_path / "w.viser")
    assert done.returncode == 2
    assert "Some database files are missing" not in done.stderr
    assert "AAA (std_msgs/msg/String, 804)" in done.stderr
