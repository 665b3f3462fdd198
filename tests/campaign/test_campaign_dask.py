"""The Dask engine against a real ``distributed.LocalCluster`` of worker processes."""

from __future__ import annotations

import functools
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from campaign_hooks import DIE_AT, attempts_of, die_at_three, die_counting, sleepy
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


@pytest.fixture(scope="module")
def scheduler() -> Iterator[str]:
    # Dask's own setting (allowed-failures 3) on purpose: the engine must make its one retry
    # the only one on a scheduler configured like any other.
    cluster = distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        dashboard_address=":0",  # a free port: other tests or clusters may hold 8787
        host="127.0.0.1",
        silence_logs=40,
    )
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
    assert "lost on the cluster" in rows[DIE_AT]["reason"]
    # Nothing else is lost silently. A run whose input or stored result went with the dying
    # worker is submitted again without spending its retry; but one that Dask had queued on
    # that worker behind the crasher (it places two runs on one worker while the other
    # restarts) dies with it, as the crasher does, and after two such losses it is an error
    # row saying so.
    for k, r in enumerate(rows):
        if k != DIE_AT:
            assert r["status"] != "error" or "lost on the cluster" in r["reason"], r


@pytest.mark.slow
def test_a_dask_run_that_kills_its_worker_is_tried_exactly_twice(
    scheduler: str, tmp_path: Path
) -> None:
    task = functools.partial(die_counting, str(tmp_path))
    engine = dask_engine(scheduler, task=task)
    engine.window = 1  # one run in flight: no neighbour shares the dying worker
    s = run_campaign(M, CampaignSpec(runs=5, seed=2), engine)
    rows = s["rows"]
    assert [r["status"] == "error" for r in rows] == [k == DIE_AT for k in range(5)], rows
    assert "lost on the cluster" in rows[DIE_AT]["reason"]
    assert attempts_of(str(tmp_path), DIE_AT) == 2  # the run and one retry, none by Dask
    assert all(attempts_of(str(tmp_path), k) == 1 for k in range(5) if k != DIE_AT)
    with distributed.Client(scheduler, set_as_default=False) as client:
        # The scheduler's own setting is back once the campaign has ended.
        assert client.run_on_scheduler(lambda dask_scheduler: dask_scheduler.allowed_failures) == 3


def test_an_unreachable_scheduler_is_a_clear_error() -> None:
    engine = dask_engine("tcp://127.0.0.1:9")
    engine.connect_timeout_s = 1.0
    with pytest.raises(
        RuntimeError, match=r"cannot reach the Dask scheduler at tcp://127\.0\.0\.1:9"
    ):
        list(engine.map_runs(M.model_dump_json(), CampaignSpec(runs=1), [0]))
