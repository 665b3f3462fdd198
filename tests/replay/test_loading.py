"""Replaying from a real MCAP log: written by the run-log writer, read back by its reader."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import weed_core.runlog as runlog
from app.replay.demo import demo_recorder
from app.replay.headless import HeadlessClient
from app.replay.server import ReplayServer
from app.replay.service import load_run_file


def _write_log(path: Path, duration_s: float = 60.0) -> None:
    rec = demo_recorder(duration_s, 10.0, 20.0, 0.8)
    writer = runlog.McapRecorder(path)
    assert rec.header is not None
    writer.begin(rec.header)
    for s in rec.states:
        writer.state(s)
    for f in rec.frames:
        writer.camera(f)
    for e in rec.events:
        writer.event(e)
    writer.end(rec.summary or {})
    close = getattr(writer, "close", None)
    if callable(close):
        close()


def test_a_logged_run_replays_with_its_mission_from_the_log_alone(
    tmp_path: Path, server: ReplayServer
) -> None:
    log = tmp_path / "run.mcap"
    _write_log(log)
    data = load_run_file(log)
    assert data.info.mission is not None  # the mission travels inside the log
    client = HeadlessClient(f"ws://127.0.0.1:{server.port}{server.open('logged', data)}")
    try:
        (view,) = server.wait_for_clients(1)
        assert view.static is not None and view.robot is not None
        assert "obstacles/known_building" in view.static.handles
        assert np.asarray(view.static.handles["track"].points).shape[0] == len(data.t_s) - 1
        pose = view.seek(30.0)
        assert pose is not None
        i = int(np.searchsorted(data.t_s, data.t_s[0] + 30.0))
        assert pose.x_m == pytest.approx(data.x_m[i], abs=1e-6)
    finally:
        client.close()


def test_a_file_that_is_not_a_log_is_refused_naming_it(tmp_path: Path) -> None:
    bad = tmp_path / "holiday.mcap"
    bad.write_bytes(b"these are not the bytes you are looking for")
    with pytest.raises(ValueError, match=r"holiday\.mcap"):
        load_run_file(bad)


def test_a_reader_that_can_skip_topics_is_asked_for_the_replay_topics_only(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, small_run: object
) -> None:
    from weed_core.runlog import topics as tp

    asked: dict[str, object] = {}

    def read_run(path: Path, topics: set[str] | None = None) -> object:
        asked["topics"] = topics
        return small_run

    monkeypatch.setattr(runlog, "read_run", read_run, raising=False)
    log = tmp_path / "run.mcap"
    log.write_bytes(b"")
    assert load_run_file(log) is small_run
    assert asked["topics"] == {tp.POSE, tp.MODULES, tp.STATUS, tp.CAMERA, tp.EVENTS}
