"""Every message of whole logs we write, simulated and imported, validates against its schema.

The validator is ``jsonschema`` (Draft 2020-12, the dialect the schemas declare), the schemas
are the ones embedded in each log (read back with the ``mcap`` library), and every message of
the file is checked, not a sample: an imported run has no estimate, module angles, covariance
or identification range, and those must be left out or written as the schema allows.
"""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import jsonschema
import pytest
from mcap.reader import make_reader

from tests.rosbag_util import (
    as_humble_sqlite,
    drive_messages,
    write_mcap_ros2,
    write_rosbag2,
    zip_folder,
)
from weed_core.mission.formats import load_mission
from weed_core.runlog import McapRecorder, read_run
from weed_core.runlog import topics as tp
from weed_core.runlog.foreign import convert_log
from weed_core.sim import run as simulate

ROOT = Path(__file__).parent.parent.parent
TEST1_BAG = ROOT / "tests" / "data" / "logs" / "robot_localization" / "test1.bag"


def invalid_messages(path: Path) -> tuple[Counter[str], list[str]]:
    """Validate every message of a log; return the count per topic and the first failures."""
    seen: Counter[str] = Counter()
    failures: list[str] = []
    validators: dict[int, jsonschema.protocols.Validator] = {}
    with path.open("rb") as f:
        for schema, channel, message in make_reader(f).iter_messages(log_time_order=False):
            assert schema is not None and schema.encoding == "jsonschema", channel.topic
            if schema.id not in validators:
                doc = json.loads(schema.data)
                jsonschema.Draft202012Validator.check_schema(doc)
                validators[schema.id] = jsonschema.Draft202012Validator(doc)
            seen[channel.topic] += 1
            for err in validators[schema.id].iter_errors(json.loads(message.data)):
                if len(failures) < 10:
                    failures.append(
                        f"{channel.topic} at {message.log_time}: {err.json_path} {err.message}"
                    )
    return seen, failures


@pytest.mark.slow
@pytest.mark.parametrize("name", ["mod-qe1-road"])
def test_a_simulated_mission_log_is_valid_message_for_message(tmp_path: Path, name: str) -> None:
    path = tmp_path / "run.mcap"
    mission = load_mission(ROOT / "missions" / f"{name}.mission.json")
    with McapRecorder(path) as rec:
        simulate(mission, seed=3, recorder=rec)
    seen, failures = invalid_messages(path)
    assert failures == []
    # every topic but the camera (this mission has no scan; test_runlog_schemas has frames)
    assert set(tp.TOPICS) - {tp.CAMERA} <= set(seen)
    assert seen[tp.POSE] > 5000 and seen[tp.POSE_ESTIMATE] > 2500


@pytest.mark.slow
def test_robot_localizations_test1_bag_imports_to_a_valid_log(tmp_path: Path) -> None:
    dest = tmp_path / "run.mcap"
    notes = convert_log(TEST1_BAG, dest)
    seen, failures = invalid_messages(dest)
    assert failures == []
    # 3,952 odometry messages thinned to 20 Hz, all 989 fixes, the IMU as the compass
    assert seen[tp.POSE] == notes.counts["states"] == 3952
    assert seen[tp.GPS] == 989 and seen[tp.COMPASS] == 11865
    assert seen[tp.POSE_ESTIMATE] == 0  # an imported log has only its track
    run = read_run(dest)
    assert len(run.gps_t_s) == 989 and (run.route_index == -1).all()
    # the anchored track ends within a few metres of the last fix (odometry drift corrected)
    end = ((run.x_m[-1] - run.gps_x_m[-1]) ** 2 + (run.y_m[-1] - run.gps_y_m[-1]) ** 2) ** 0.5
    assert end < 5.0


def _no_covariance(msgs: object) -> object:
    """The drive with a receiver that reports no covariance (position_covariance_type 0)."""
    for topic, typ, t, m in msgs:  # type: ignore[attr-defined]
        if topic == "/gps/fix":
            m = {**m, "position_covariance_type": 0}
        yield topic, typ, t, m


def test_an_imported_drive_with_pictures_and_no_covariance_is_valid(tmp_path: Path) -> None:
    src, dest = tmp_path / "drive.mcap", tmp_path / "run.mcap"
    write_mcap_ros2(src, _no_covariance(drive_messages()))  # type: ignore[arg-type]
    convert_log(src, dest)
    seen, failures = invalid_messages(dest)
    assert failures == []
    assert seen[tp.CAMERA] == 6 and seen[tp.GPS] == 13 and seen[tp.SONAR] == 121
    run = read_run(dest)
    assert run.gps_sigma_m.size == 13 and all(s != s for s in run.gps_sigma_m)  # unknown: NaN
    assert all(r != r for r in run.frame_range_m)


def test_an_imported_humble_bag_is_valid(tmp_path: Path) -> None:
    bag = as_humble_sqlite(write_rosbag2(tmp_path / "bag", drive_messages()))
    dest = tmp_path / "run.mcap"
    convert_log(zip_folder(bag, tmp_path / "bag.zip"), dest, typestore="ros2_humble")
    seen, failures = invalid_messages(dest)
    assert failures == [] and seen[tp.SONAR] == 121 and seen[tp.POSE] == 601
