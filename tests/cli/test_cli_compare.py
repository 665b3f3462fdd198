"""``weed compare`` and ``weed replay`` on ROS bags and simulated runs, through the command line."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from app.cli import main
from tests.rosbag_util import (
    drive_messages,
    drive_mission,
    write_mcap_ros2,
    write_rosbag2,
    zip_folder,
)


def _drive_mission(path: Path) -> Path:
    """Write the plan the ROS drive follows as a native mission file."""
    path.write_text(json.dumps(drive_mission()))
    return path


def _json(capsys: pytest.CaptureFixture[str], argv: list[str]) -> dict[str, Any]:
    assert main(argv) == 0
    out: dict[str, Any] = json.loads(capsys.readouterr().out)
    return out


def test_weed_compare_a_ros_bag_with_its_plan(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bag = zip_folder(write_rosbag2(tmp_path / "bag", drive_messages()), tmp_path / "bag.zip")
    plan = _drive_mission(tmp_path / "plan.json")
    c = _json(capsys, ["compare", str(bag), "--mission", str(plan), "--json"])
    assert c["cross_track_m"]["max"] < 0.01
    assert c["waypoints_reached"] == 3
    assert c["legs"][1]["time_s"] == pytest.approx(30.0, abs=0.15)
    assert main(["compare", str(bag), "--mission", str(plan)]) == 0
    text = capsys.readouterr().out
    assert "3/3 reached" in text and "cross-track error: mean 0 m" in text


def test_weed_compare_needs_a_plan_for_a_log_without_one(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    write_mcap_ros2(tmp_path / "drive.mcap", drive_messages())
    assert main(["compare", str(tmp_path / "drive.mcap")]) == 2
    assert "--mission FILE" in capsys.readouterr().err


@pytest.mark.slow
def test_a_real_run_beside_its_simulation(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    plan = _drive_mission(tmp_path / "plan.json")
    sim = tmp_path / "sim.mcap"
    assert main(["simulate", str(plan), "--seed", "3", "--out", str(sim), "--json"]) == 0
    capsys.readouterr()
    c = _json(capsys, ["compare", str(sim), "--json"])  # the simulation carries its mission
    assert c["waypoints_reached"] == 3 and c["legs"][0]["from"] == "origin"
    assert c["cross_track_m"]["p95"] < 3.0
    write_mcap_ros2(tmp_path / "drive.mcap", drive_messages())
    both = _json(
        capsys,
        [
            "compare",
            str(tmp_path / "drive.mcap"),
            "--mission",
            str(plan),
            "--with",
            str(sim),
            "--json",
        ],
    )
    assert both["run"]["cross_track_m"]["max"] < 0.01
    assert both["other"]["waypoints_reached"] == 3
    # the simulated robot drove the same lines: the real track stays within a few metres of it
    assert both["divergence_m"]["p95"] < 3.0


def test_weed_replay_exports_a_ros_bag(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    write_mcap_ros2(tmp_path / "drive.mcap", drive_messages())
    out = tmp_path / "drive.viser"
    assert (
        main(
            [
                "replay",
                str(tmp_path / "drive.mcap"),
                "--topics",
                "gps=/gps/fix",
                "--export",
                str(out),
            ]
        )
        == 0
    )
    assert out.stat().st_size > 1000
    assert main(["replay", str(tmp_path / "drive.mcap"), "--topics", "gps=/none"]) == 2
    err = capsys.readouterr().err
    assert "no topic '/none' for gps" in err and str(tmp_path) not in err.split(": ", 2)[-1]


def test_weed_replay_reads_a_rosbag2_folder(tmp_path: Path) -> None:
    from app.commands.replay import load_any_log

    bag = write_rosbag2(tmp_path / "bag", drive_messages())
    data = load_any_log(bag)
    assert len(data.t_s) == 601 and data.info.source == "rosbag2-sqlite"
    db3 = next(bag.glob("*.db3"))
    assert len(load_any_log(db3).t_s) == 601  # its metadata.yaml is found beside it
