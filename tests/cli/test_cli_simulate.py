"""``weed simulate``: the summary JSON of DESIGN, exit codes, clear errors for bad input."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from simkit import line, mission, route

from app.cli import main

KEYS = {
    "status",
    "reason",
    "sim_time_s",
    "wall_time_s",
    "distance_m",
    "waypoints_reached",
    "route_switches",
    "targets_identified",
    "min_clearance_m",
    "peak_driver_temp_c",
    "derated_time_s",
}


def test_simulate_json_prints_one_summary_object(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    m = mission([route("p", [(0, 0), (30, 0)])], name="cli")
    path = tmp_path / "m.json"
    path.write_text(m.model_dump_json())
    assert main(["simulate", str(path), "--seed", "3", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out.keys() >= KEYS
    assert out["status"] == "completed" and out["waypoints_reached"] == {"p": 2}
    assert 25.0 < out["distance_m"] < 35.0


def test_simulate_failed_mission_exits_1(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    wall = line("wall", [(15, -20), (15, 20)], kind="wall", width_m=0.5)
    m = mission(
        [route("p", [(0, 0), (30, 0)])],
        world={"obstacles": [wall]},
        settings={"progress": {"time_allowance_s": 15}},
    )
    path = tmp_path / "m.json"
    path.write_text(m.model_dump_json())
    assert main(["simulate", str(path), "--json"]) == 1
    out = json.loads(capsys.readouterr().out)
    assert (out["status"], out["reason"]) == ("failed", "blocked")


def test_simulate_bad_file_names_the_problem(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "bad.json"
    path.write_text('{"origin": {"lat": 95, "lon": 0}, "routes": []}')
    assert main(["simulate", str(path)]) == 2
    err = capsys.readouterr().err
    assert "bad.json" in err and "lat" in err
    assert main(["simulate", str(tmp_path / "missing.json")]) == 2
    assert "missing.json" in capsys.readouterr().err


def test_simulate_out_writes_a_log_that_reads_back(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from mcap.reader import make_reader

    import weed_core.runlog as runlog

    m = mission([route("p", [(0, 0), (30, 0)])], name="cli-log")
    path = tmp_path / "m.json"
    path.write_text(m.model_dump_json())
    log = tmp_path / "run.mcap"
    assert main(["simulate", str(path), "--out", str(log), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    with log.open("rb") as f:
        topics = {ch.topic for ch in make_reader(f).get_summary().channels.values()}
    assert len(topics) >= 4
    data = runlog.read_run(log)
    assert len(data.t_s) > 100 and len(data.gps_t_s) > 100
    assert data.info.summary["status"] == summary["status"] == "completed"


def test_same_seed_writes_the_same_messages(tmp_path: Path) -> None:
    from mcap.reader import make_reader

    m = mission([route("p", [(0, 0), (20, 0)])], name="twice")
    path = tmp_path / "m.json"
    path.write_text(m.model_dump_json())

    def messages(seed: int, name: str) -> list[tuple[str, int, bytes]]:
        log = tmp_path / name
        assert main(["simulate", str(path), "--seed", str(seed), "--out", str(log), "--quiet"]) == 0
        with log.open("rb") as f:
            return [(c.topic, m.log_time, m.data) for _, c, m in make_reader(f).iter_messages()]

    a, b, c = messages(5, "a.mcap"), messages(5, "b.mcap"), messages(6, "c.mcap")
    assert a == b  # only the summary's wall-clock time differs between the files
    assert a != c
