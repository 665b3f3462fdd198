"""The local engine: identical rows for any worker count, streaming, dead workers, cancel."""

from __future__ import annotations

import functools
import multiprocessing as mp
import os
import signal
import threading
import time
from pathlib import Path

import pytest
from campaign_hooks import (
    DIE_AT,
    attempts_of,
    die_counting,
    die_once,
    pools,
    raising,
    sleepy,
    whose,
)
from simkit import box, mission, poly, route

from weed_core.campaign import CampaignSpec, local_engine, parse_vary, run_campaign

ROCK = box("rock", 20, -2, 22, 1, kind="rock", height_m=1)
FENCE = [(-30, -30), (70, -30), (70, 30), (-30, 30)]
M = mission(
    [route("p", [(0, 0), (40, 0)])],
    world={"obstacles": [ROCK]},
    geofence={"points": poly("g", FENCE)["points"]},
)
VARY = (
    parse_vary("robot.gps.sigma_m=0.3:1.5"),
    parse_vary("world.unknown_obstacles=0:3"),
    parse_vary("speed_profile=conservative,maximum"),
)


def _rows(summary: dict[str, object]) -> list[dict[str, object]]:
    rows = summary["rows"]
    assert isinstance(rows, list)
    return rows


@pytest.mark.slow
def test_one_and_two_workers_give_identical_rows_and_a_seed_repeats() -> None:
    spec = CampaignSpec(runs=6, seed=21, vary=VARY)
    one = run_campaign(M, spec, local_engine(1))
    two = run_campaign(M, spec, local_engine(2))
    again = run_campaign(M, spec, local_engine(2))
    assert _rows(one) == _rows(two) == _rows(again)
    assert [r["index"] for r in _rows(one)] == list(range(6))
    assert {r["status"] for r in _rows(one)} <= {"completed", "failed"}
    other = run_campaign(M, CampaignSpec(runs=6, seed=22, vary=VARY), local_engine(2))
    assert [r["params"] for r in _rows(other)] != [r["params"] for r in _rows(one)]


def test_a_worker_that_dies_loses_only_its_run_retried_once_then_an_error_row(
    tmp_path: Path,
) -> None:
    spec = CampaignSpec(runs=6, seed=1)
    task = functools.partial(die_counting, str(tmp_path))
    s = run_campaign(M, spec, local_engine(2, task=task))
    assert attempts_of(str(tmp_path), DIE_AT) == 2  # the run and exactly one retry
    assert all(attempts_of(str(tmp_path), k) == 1 for k in range(6) if k != DIE_AT)
    rows = _rows(s)
    assert [r["index"] for r in rows] == list(range(6))
    dead = rows[DIE_AT]
    assert dead["status"] == "error" and "worker died twice" in str(dead["reason"])
    assert "exit code 7" in str(dead["reason"])
    assert all(r["status"] != "error" for r in rows if r is not dead)
    assert s["outcomes"]["error"] == 1  # type: ignore[index]


@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="counts threads in /proc")
def test_workers_run_numpy_with_one_thread_and_the_parent_environment_is_untouched() -> None:
    before = dict(os.environ)
    rows = list(local_engine(2, task=pools).map_runs("{}", CampaignSpec(runs=2), range(2)))
    assert [r.reason for r in rows] == ["1,1,1;1"] * 2
    assert dict(os.environ) == before


def test_a_run_whose_worker_died_once_succeeds_on_the_retry(tmp_path: Path) -> None:
    marker = tmp_path / "died"
    spec = CampaignSpec(runs=5, seed=1)
    task = functools.partial(die_once, str(marker))
    s = run_campaign(M, spec, local_engine(2, task=task))
    assert marker.exists()  # the worker did die
    assert all(r["status"] != "error" for r in _rows(s))
    plain = run_campaign(M, spec, local_engine(1))
    assert _rows(s) == _rows(plain)


def test_a_worker_killed_while_idle_is_replaced_and_no_run_is_lost() -> None:
    engine = local_engine(2, task=whose)
    rows = []
    for row in engine.map_runs(M.model_dump_json(), CampaignSpec(runs=8), range(8)):
        if not rows:  # SIGKILL the worker that just answered, before it gets its next run
            os.kill(int(str(row.reason)), signal.SIGKILL)
            time.sleep(0.5)
        rows.append(row)
    assert sorted(r.index for r in rows) == list(range(8))
    assert all(r.status == "completed" for r in rows)
    assert len({r.reason for r in rows}) >= 3  # a third worker took the dead one's place


def test_an_exception_in_a_task_becomes_an_error_row_not_a_crash() -> None:
    s = run_campaign(M, CampaignSpec(runs=4), local_engine(2, task=raising))
    reasons = [r["reason"] for r in _rows(s)]
    assert [r["status"] for r in _rows(s)] == ["completed", "error", "completed", "error"]
    assert reasons[1] == "RuntimeError: broken run 1"


def test_a_run_that_raises_inside_the_simulator_is_an_error_row() -> None:
    from weed_core.campaign import simulate_run

    # A mission text that does not parse makes the run raise before it simulates.

    row = simulate_run("{not json", CampaignSpec(runs=1), 0)
    assert row.status == "error" and row.reason is not None and "ValidationError" in row.reason


def test_rows_stream_back_as_runs_finish() -> None:
    engine = local_engine(2, task=sleepy)
    t0 = time.monotonic()
    arrivals = []
    for row in engine.map_runs(M.model_dump_json(), CampaignSpec(runs=7), [0, 6]):
        arrivals.append((row.index, time.monotonic() - t0))
    assert [i for i, _ in arrivals] == [0, 6]
    assert arrivals[1][1] - arrivals[0][1] > 2.5  # run 0 came back long before run 6 ended


def test_cancel_stops_the_campaign_within_a_second_and_ends_its_workers() -> None:
    cancel = threading.Event()
    engine = local_engine(2, task=sleepy)
    got = []
    done = threading.Event()
    stopped_at: list[float] = []

    def consume() -> None:
        for row in engine.map_runs(M.model_dump_json(), CampaignSpec(runs=60), [0, 30, 40], cancel):
            got.append(row.index)
        stopped_at.append(time.monotonic())
        done.set()

    t = threading.Thread(target=consume)
    t.start()
    deadline = time.monotonic() + 60.0  # worker start-up is slow on a loaded machine
    while not got and time.monotonic() < deadline:
        time.sleep(0.05)
    assert got == [0]  # workers started, run 0 back, runs 30 and 40 sleeping
    cancel.set()
    t_cancel = time.monotonic()
    assert done.wait(5.0)
    t.join()
    assert stopped_at[0] - t_cancel < 1.0
    assert got == [0]
    deadline = time.monotonic() + 2.0
    while mp.active_children() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not [p for p in mp.active_children() if p.name == "weed-campaign-worker"]


def test_run_campaign_reports_rows_to_on_row_and_a_cancelled_summary() -> None:
    cancel = threading.Event()
    seen = []

    def on_row(row: object) -> None:
        seen.append(row)
        cancel.set()  # stop after the first row

    s = run_campaign(M, CampaignSpec(runs=40), local_engine(1), on_row=on_row, cancel=cancel)
    assert len(seen) == 1 and s["runs"] == 1 and s["cancelled"] is True
    assert s["engine"] == "local" and s["runs_per_s"] > 0  # type: ignore[operator]


def test_cancel_while_the_workers_still_start_python_stops_within_a_second(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # On a loaded machine a worker takes seconds to start Python. A large mission (the
    # finale's is 300 kB) must not wait in a full pipe for it to read, holding the engine away
    # from its cancel check: here every worker spends 3 s in its site start-up.
    slow = "import sys, time\nif '--multiprocessing-fork' in sys.argv:\n    time.sleep(3.0)\n"
    (tmp_path / "sitecustomize.py").write_text(slow)
    path = [str(tmp_path), *filter(None, [os.environ.get("PYTHONPATH")])]
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(path))
    cancel = threading.Event()
    stopped_at: list[float] = []

    def consume() -> None:
        big = "x" * 400_000  # stands in for a large mission: sleepy does not read it
        for _ in local_engine(2, task=sleepy).map_runs(big, CampaignSpec(runs=9), [1, 2], cancel):
            pass
        stopped_at.append(time.monotonic())

    t = threading.Thread(target=consume)
    t.start()
    time.sleep(0.5)
    assert not stopped_at
    cancel.set()
    t_cancel = time.monotonic()
    t.join(10.0)
    assert stopped_at and stopped_at[0] - t_cancel < 1.0
    assert not [p for p in mp.active_children() if p.name == "weed-campaign-worker"]
