"""``weed campaign`` and ``weed simulate --campaign-run``: output, files, replay, bad input."""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from subprocess import Popen
from typing import Any

import pytest
from mcap.reader import make_reader
from simkit import box, mission, poly, route

from app.cli import main

FENCE = [(-30, -30), (70, -30), (70, 30), (-30, 30)]
AHEAD = [(45, -5), (70, -5), (70, 5), (45, 5)]
KEYS = {
    "runs",
    "success_rate",
    "success_ci95",
    "outcomes",
    "sim_time_s",
    "within_budget_rate",
    "route_switch_rate",
    "targets",
    "engine",
    "wall_time_s",
    "runs_per_s",
    "sensitivity",
}
COLUMNS = [
    "seed",
    "status",
    "reason",
    "sim_time_s",
    "distance_m",
    "route_switches",
    "targets_identified",
    "peak_driver_c",
    "derated_s",
]


@pytest.fixture
def mission_file(tmp_path: Path) -> Path:
    m = mission(
        [route("p", [(0, 0), (40, 0)])],
        world={
            "obstacles": [box("rock", 20, -2, 22, 1, kind="rock", height_m=1)],
            "targets": [{"id": "t1", **poly("x", [(42, 3)])["points"][0]}],
        },
        geofence={"points": poly("g", FENCE)["points"]},
    )
    path = tmp_path / "m.json"
    path.write_text(m.model_dump_json())
    return path


def test_campaign_json_and_out_write_the_design_keys_and_columns(
    mission_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    args = ["campaign", str(mission_file), "--runs", "4", "--seed", "5", "--workers", "2"]
    args += ["--vary", "robot.gps.sigma_m=0.5:1.5", "--vary", "world.unknown_obstacles=0:2"]
    assert main([*args, "--json", "--out", str(out)]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s.keys() >= KEYS and s["runs"] == 4 and s["engine"] == "local"
    assert "rows" not in s
    assert sum(s["outcomes"].values()) == 4
    assert set(s["targets"]) == {"t1"}
    with (out / "runs.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 4
    header = list(rows[0])
    assert set(COLUMNS) <= set(header)
    assert header[-2:] == ["robot.gps.sigma_m", "world.unknown_obstacles"]
    assert [int(r["seed"]) for r in rows] == [5, 6, 7, 8]
    assert all(0.5 <= float(r["robot.gps.sigma_m"]) <= 1.5 for r in rows)
    saved = json.loads((out / "summary.json").read_text())
    assert saved["spec"] == {
        "runs": 4,
        "seed": 5,
        "vary": ["robot.gps.sigma_m=0.5:1.5", "world.unknown_obstacles=0:2"],
    }
    assert saved["success_rate"] == s["success_rate"]


def test_campaign_json_with_random_targets_has_the_identified_keys(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    m = mission(
        [route("p", [(0, 0), (40, 0)])],
        geofence={"points": poly("g", FENCE)["points"]},
        interest_areas=[{"id": "i", "points": poly("i", AHEAD)["points"]}],
        survey={"target_class": "vehicle"},
    )
    path = tmp_path / "m.json"
    path.write_text(m.model_dump_json())
    args = ["campaign", str(path), "--runs", "3", "--workers", "1"]
    assert main([*args, "--vary", "world.random_targets=2:3", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s.keys() >= KEYS | {"targets_identified_mean", "targets_identified_p10"}
    assert 2 <= s["targets_drawn_mean"] <= 3
    # A 2 m vehicle is identified within ~100 m: every one in this strip ahead of the robot
    # (within 10 deg of its heading, 5-30 m beyond the route's end) is.
    assert s["targets_identified_mean"] == s["targets_drawn_mean"]
    assert main([*args, "--vary", "world.random_targets=2"]) == 0
    assert "random targets identified: mean 2.00 of 2.00 drawn" in capsys.readouterr().out
    assert main([*args, "--vary", "world.random_targets=2.5"]) == 2
    assert "world.random_targets: 2.5 is not a whole count" in capsys.readouterr().err


def test_campaign_human_output_shows_interval_outcomes_and_sensitivity(
    mission_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["campaign", str(mission_file), "--runs", "3", "--workers", "1"]
    assert main([*args, "--vary", "speed_profile=conservative,maximum"]) == 0
    text = capsys.readouterr().out
    assert "3 runs on local: success" in text and "Wilson interval" in text
    assert "outcomes:" in text and "speed_profile:" in text and "conservative" in text


def test_a_campaign_run_replays_in_full_with_its_log(
    mission_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    vary = ["--vary", "world.unknown_obstacles=4", "--vary", "robot.gps.sigma_m=0.5:1.5"]
    args = ["campaign", str(mission_file), "--runs", "3", "--seed", "9", "--workers", "2"]
    assert main([*args, *vary, "--out", str(out), "--json"]) == 0
    capsys.readouterr()
    with (out / "runs.csv").open() as f:
        row = list(csv.DictReader(f))[2]
    log = tmp_path / "run2.mcap"
    replay = ["simulate", str(mission_file), "--campaign", str(out / "summary.json")]
    code = main([*replay, "--campaign-run", "2", "--out", str(log), "--json"])
    s = json.loads(capsys.readouterr().out)
    assert code == (0 if row["status"] == "completed" else 1)
    assert s["status"] == row["status"]
    assert s["sim_time_s"] == float(row["sim_time_s"])
    assert s["distance_m"] == float(row["distance_m"])
    with log.open("rb") as f:
        reader = make_reader(f)
        topics = {ch.topic for ch in reader.get_summary().channels.values()}  # type: ignore[union-attr]
        assert reader.get_summary().statistics.message_count > 100  # type: ignore[union-attr]
        attached = {a.name: json.loads(a.data) for a in reader.iter_attachments()}
    assert len(topics) >= 3
    (logged,) = [v for k, v in attached.items() if "mission" in k]
    # The log holds the run's own world: the mission's rock plus the 4 random obstacles.
    world_ids = [o["id"] for o in logged["world"]["obstacles"]]
    assert world_ids[0] == "rock" and len(world_ids) == 5
    assert all(i.startswith("campaign-") for i in world_ids[1:])
    # The same run from the seed and --vary on the command line.
    again = ["simulate", str(mission_file), "--seed", "9", *vary, "--campaign-run", "2", "--json"]
    main(again)
    assert json.loads(capsys.readouterr().out)["distance_m"] == s["distance_m"]


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--vary", "robot.gps.nope=1"], "robot.gps.nope: no such setting"),
        (["--vary", "speed_profile"], "expected KEY=SPEC"),
        (["--workers", "0"], "--workers"),
        (["--vary", "world.unknown_obstacles=-2"], "world.unknown_obstacles"),
    ],
)
def test_campaign_bad_input_exits_2_naming_the_problem(
    mission_file: Path, extra: list[str], needle: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["campaign", str(mission_file), "--runs", "2", *extra]) == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err


def test_campaign_run_index_outside_the_campaign_is_refused(
    mission_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    summary = tmp_path / "summary.json"
    summary.write_text(json.dumps({"spec": {"runs": 3, "seed": 0, "vary": []}}))
    args = ["simulate", str(mission_file), "--campaign", str(summary), "--campaign-run", "3"]
    assert main(args) == 2
    assert "runs 0 to 2" in capsys.readouterr().err
    summary.write_text("{}")
    assert main([*args[:-1], "0"]) == 2
    assert "not a campaign summary.json" in capsys.readouterr().err


CTRL_C_RUNS = 100000  # far more runs than a test waits for, even with the compiled simulator


@contextlib.contextmanager
def _sigint_for_children(handler: Any = signal.default_int_handler) -> Iterator[None]:
    """Start children with SIGINT as a terminal's shell gives them (default), or ``SIG_IGN``.

    A child inherits an ignored SIGINT through exec, and a suite run as a background job of a
    script (``make test > log &``: POSIX makes it ignore SIGINT) would pass that on; a command
    then rightly ignores Ctrl-C, which is what made this test hang in the full suite (issue 11).
    A Python handler here becomes the default in the child; the mask is inherited too.
    """
    previous = signal.signal(signal.SIGINT, handler)
    mask = signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        signal.signal(signal.SIGINT, previous)


def _start_campaign(mission_file: Path, handler: Any = signal.default_int_handler) -> Popen[str]:
    """Start ``weed campaign`` on 2 workers in a session of its own, as a terminal would."""
    args = [sys.executable, "-m", "app.cli", "campaign", str(mission_file)]
    with _sigint_for_children(handler):
        return subprocess.Popen(
            [*args, "--runs", str(CTRL_C_RUNS), "--workers", "2", "--json"],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,
            env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)},
        )


def _workers(pid: int) -> list[int]:
    """The campaign workers a process has started (spawned interpreters), by pid."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        with contextlib.suppress(OSError, IndexError, ValueError):
            ppid = int(stat.read_text().rsplit(")", 1)[1].split()[1])
            if ppid == pid and b"spawn_main" in stat.with_name("cmdline").read_bytes():
                found.append(int(stat.parent.name))
    return found


def _ctrl_c(proc: Popen[str]) -> tuple[str, str, float]:
    """SIGINT to the whole process group, as a terminal sends it; return out, err and seconds."""
    os.killpg(proc.pid, signal.SIGINT)
    t0 = time.monotonic()
    try:
        out, err = proc.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        # Say what the command was doing instead of only that it hung.
        os.killpg(proc.pid, signal.SIGKILL)
        out, err = proc.communicate()
        raise AssertionError(f"no exit 30 s after Ctrl-C; stderr ends: {err[-2000:]!r}") from None
    return out, err, time.monotonic() - t0


def _assert_cancelled_cleanly(out: str, err: str, seconds: float, code: int | None) -> int:
    """Exit 130 within 3 s, no traceback, the summary and the count; return the runs done."""
    assert seconds < 3.0
    assert code == 130, err
    assert "Traceback" not in err, err
    s = json.loads(out)
    assert s["cancelled"] is True and s["runs"] < CTRL_C_RUNS
    assert "error" not in s["outcomes"]  # no worker died of the Ctrl-C
    assert f"interrupted: {s['runs']} of {CTRL_C_RUNS} runs finished" in err
    runs: int = s["runs"]
    return runs


def test_ctrl_c_stops_the_campaign_within_a_second_and_prints_what_finished(
    mission_file: Path,
) -> None:
    # SIGINT to the whole process group, as a terminal sends it: the workers must not die of
    # it, the command cancels, and the finished runs are still summarized.
    proc = _start_campaign(mission_file)
    time.sleep(20.0)  # start-up (slow on a loaded machine), then a few runs
    assert proc.poll() is None
    out, err, seconds = _ctrl_c(proc)
    assert _assert_cancelled_cleanly(out, err, seconds, proc.returncode) > 0


@pytest.mark.slow
@pytest.mark.parametrize("delay_s", [0.15, 0.5])
def test_ctrl_c_while_the_workers_start_stops_cleanly(mission_file: Path, delay_s: float) -> None:
    # The moment that used to go wrong: a worker still starting Python and importing numpy had
    # not yet ignored SIGINT, died of it with a traceback and counted as lost. SIGINT goes out
    # just after the first worker exists (it takes a second or more to start), or later.
    proc = _start_campaign(mission_file)
    deadline = time.monotonic() + 60.0
    while not _workers(proc.pid):
        assert proc.poll() is None and time.monotonic() < deadline, "no worker started"
        time.sleep(0.005)
    time.sleep(delay_s)
    out, err, seconds = _ctrl_c(proc)
    _assert_cancelled_cleanly(out, err, seconds, proc.returncode)


@pytest.mark.slow
def test_a_campaign_started_with_sigint_ignored_is_not_stopped_by_it(mission_file: Path) -> None:
    # A background job of a script ignores SIGINT (POSIX): Ctrl-C meant for the foreground
    # must not stop it. The command keeps the disposition it was given.
    proc = _start_campaign(mission_file, signal.SIG_IGN)
    try:
        deadline = time.monotonic() + 60.0
        while len(_workers(proc.pid)) < 2:
            assert proc.poll() is None and time.monotonic() < deadline, "no workers started"
            time.sleep(0.05)
        os.killpg(proc.pid, signal.SIGINT)
        time.sleep(2.0)
        assert proc.poll() is None
    finally:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.communicate(timeout=30)
    assert proc.returncode == -signal.SIGTERM


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_bar_on_a_terminal_shows_runs_success_and_eta(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from app.commands.campaign import CampaignBar
    from weed_core.campaign import RunRow

    tty = _Tty()
    monkeypatch.setattr(sys, "stderr", tty)
    bar = CampaignBar(4, enabled=True)
    for i, status in enumerate(["completed", "failed", "completed", "completed"]):
        bar(RunRow(index=i, seed=i, status=status, reason=None))
    bar.close()
    last = tty.getvalue().split("\r")[-1]
    assert "4/4 runs" in last and "success  75%" in last and "ETA" in last
    piped = io.StringIO()  # not a terminal: no bar at all
    monkeypatch.setattr(sys, "stderr", piped)
    quiet = CampaignBar(2, enabled=True)
    quiet(RunRow(index=0, seed=0, status="completed", reason=None))
    quiet.close()
    assert piped.getvalue() == ""
