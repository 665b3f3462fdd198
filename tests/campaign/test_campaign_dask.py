"""The Dask engine against a real ``distributed.LocalCluster`` of worker processes."""

from __future__ import annotations

import functools
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from campaign_hooks import (
    DIE_AT,
    attempts_of,
    die_at_three,
    die_counting,
    most_at_once,
    sleepy,
    stamped,
)
from simkit import box, mission, poly, route

from weed_core.campaign import (
    CampaignSpec,
    dask_engine,
    local_engine,
    parse_vary,
    run_campaign,
)

distributed = pytest.importorskip("distributed")

FENCE = [(-30, -30), (70, -30), (70, 30), (-30, 30)]
M = mission(
    [route("p", [(0, 0), (40, 0)])],
    world={"obstacles": [box("rock", 20, -2, 22, 1, kind="rock", height_m=1)]},
    geofence={"points": poly("g", FENCE)["points"]},
)


def _cluster(threads: int) -> Any:
    return distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=threads,
        processes=True,
        dashboard_address=":0",  # a free port: other tests or clusters may hold 8787
        host="127.0.0.1",
        silence_logs=40,
    )


@pytest.fixture(scope="module")
def scheduler() -> Iterator[str]:
    # Dask's own setting (allowed-failures 3) on purpose: the engine must make its one retry
    # the only one on a scheduler configured like any other.
    cluster = _cluster(threads=1)
    assert cluster.scheduler.allowed_failures == 3
    try:
        yield str(cluster.scheduler_address)
    finally:
        cluster.close()


@pytest.mark.slow
def test_a_dask_campaign_equals_the_local_one_row_for_row(scheduler: str) -> None:
    vary = (
        parse_vary("robot.gps.sigma_m=0.3:1.5"),
        parse_vary("world.unknown_obstacles=0:3"),
        parse_vary("settings.progress.time_allowance_s=8,60"),
    )
    spec = CampaignSpec(runs=6, seed=13, vary=vary)
    on_dask = run_campaign(M, spec, dask_engine(scheduler))
    local = run_campaign(M, spec, local_engine(2))
    assert on_dask["engine"] == "dask" and local["engine"] == "local"
    assert on_dask["rows"] == local["rows"]
    strip = ("engine", "wall_time_s", "runs_per_s")
    assert {k: v for k, v in on_dask.items() if k not in strip} == {
        k: v for k, v in local.items() if k not in strip
    }


@pytest.mark.slow
def test_cancel_stops_a_dask_campaign_within_a_second(scheduler: str) -> None:
    cancel = threading.Event()
    engine = dask_engine(scheduler, task=sleepy)
    rows = engine.map_runs(M.model_dump_json(), CampaignSpec(runs=60), [0, 20, 30], cancel)
    first = next(rows)
    assert first.index == 0
    cancel.set()
    t0 = time.monotonic()
    rest = list(rows)
    assert time.monotonic() - t0 < 1.0
    assert rest == []


@pytest.mark.slow
def test_a_dask_worker_that_dies_loses_only_its_run_then_an_error_row(scheduler: str) -> None:
    s = run_campaign(M, CampaignSpec(runs=5, seed=2), dask_engine(scheduler, task=die_at_three))
    rows = s["rows"]
    assert [r["index"] for r in rows] == list(range(5))
    assert rows[DIE_AT]["status"] == "error"
    assert "lost on the cluster: its worker died running it alone, twice" in rows[DIE_AT]["reason"]
    # Every innocent run completes: the engine places one run per worker thread itself, so
    # none is queued behind the crasher on its worker, and a run lost only with its input or
    # its stored result is submitted again without spending a try.
    assert [r["status"] == "error" for r in rows] == [k == DIE_AT for k in range(5)], rows


@pytest.mark.slow
def test_a_dask_run_that_kills_its_worker_is_tried_exactly_twice(
    scheduler: str, tmp_path: Path
) -> None:
    task = functools.partial(die_counting, str(tmp_path))
    # Both workers busy: the neighbour of the dying worker's run goes on running, and runs
    # are placed while that worker restarts.
    s = run_campaign(M, CampaignSpec(runs=5, seed=2), dask_engine(scheduler, task=task))
    rows = s["rows"]
    assert [r["status"] == "error" for r in rows] == [k == DIE_AT for k in range(5)], rows
    assert "lost on the cluster" in rows[DIE_AT]["reason"]
    assert attempts_of(str(tmp_path), DIE_AT) == 2  # the run and one retry, none by Dask
    assert all(attempts_of(str(tmp_path), k) == 1 for k in range(5) if k != DIE_AT)
    with distributed.Client(scheduler, set_as_default=False) as client:
        # The scheduler's own setting is back once the campaign has ended.
        assert client.run_on_scheduler(lambda dask_scheduler: dask_scheduler.allowed_failures) == 3


@pytest.mark.slow
def test_campaigns_on_one_cluster_share_its_threads(scheduler: str, tmp_path: Path) -> None:
    # Each campaign refills a thread the moment its run ends: without a share, the first to
    # start would hold every thread until its last run and the other would wait for all of it.
    spec = CampaignSpec(runs=6)
    times: dict[str, list[float]] = {"a": [], "b": []}

    def campaign(name: str) -> None:
        folder = tmp_path / name
        folder.mkdir()
        task = functools.partial(stamped, str(folder), -1, 0.4)
        for _ in dask_engine(scheduler, task=task).map_runs(M.model_dump_json(), spec, range(6)):
            times[name].append(time.monotonic())

    threads = [threading.Thread(target=campaign, args=(n,)) for n in times]
    for t in threads:
        t.start()
    for t in threads:
        t.join(120)
    assert [len(v) for v in times.values()] == [6, 6]
    # Each had rows while the other was still running.
    assert times["b"][0] < times["a"][-1] and times["a"][0] < times["b"][-1], times


@pytest.fixture(scope="module")
def two_thread_scheduler() -> Iterator[str]:
    """Two workers of two threads each: two runs share a worker, and die together."""
    with _cluster(threads=2) as cluster:
        yield str(cluster.scheduler_address)


@pytest.mark.slow
def test_every_thread_of_the_cluster_has_a_run(two_thread_scheduler: str, tmp_path: Path) -> None:
    task = functools.partial(stamped, str(tmp_path), -1, 1.0)
    s = run_campaign(M, CampaignSpec(runs=8), dask_engine(two_thread_scheduler, task=task))
    assert s["outcomes"] == {"completed": 8}
    # 2 workers x 2 threads: four runs at once, never more (a fifth would wait on a worker).
    assert most_at_once(str(tmp_path)) == 4


@pytest.mark.slow
def test_runs_that_die_in_company_go_again_free_then_alone(
    two_thread_scheduler: str, tmp_path: Path
) -> None:
    # Run 3 kills its worker while the run next to it there holds the other thread (for a
    # second): nobody can tell which of the two did it, so both go again without spending a
    # try, each alone on a worker; then run 3 kills two workers alone and is an error row.
    task = functools.partial(stamped, str(tmp_path), DIE_AT, 1.0)
    s = run_campaign(M, CampaignSpec(runs=8), dask_engine(two_thread_scheduler, task=task))
    rows = s["rows"]
    assert [r["status"] == "error" for r in rows] == [k == DIE_AT for k in range(8)], rows
    assert "died running it alone, twice" in rows[DIE_AT]["reason"]
    assert attempts_of(str(tmp_path), DIE_AT) == 3  # once in company, twice alone
    # Its one neighbour (T - 1 = 1 run) went again; whether it had started before the worker
    # died (and left a file) is up to the worker's threads.
    again = [attempts_of(str(tmp_path), k) - 1 for k in range(8) if k != DIE_AT]
    assert set(again) <= {0, 1} and sum(again) <= 1, again


def test_an_unreachable_scheduler_is_a_clear_error() -> None:
    engine = dask_engine("tcp://127.0.0.1:9")
    engine.connect_timeout_s = 1.0
    with pytest.raises(
        RuntimeError, match=r"cannot reach the Dask scheduler at tcp://127\.0\.0\.1:9"
    ):
        list(engine.map_runs(M.model_dump_json(), CampaignSpec(runs=1), [0]))
