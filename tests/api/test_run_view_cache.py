"""The run views' cache: the bytes it keeps are the readable views' bytes, a replaced log is read
again, a log is parsed once for callers that ask at the same time, and after a restart the
server answers the same views from the log alone."""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path
from typing import Any

import httpx
import pytest
from api_server import start_server
from api_wait import start_run, wait_run

from app import runfiles, runimages, runviewcache, runviews
from app.conditional import json_bytes
from app.jsonsafe import json_safe
from app.oncecache import OnceCache
from app.store import Store
from weed_core.mission import Mission
from weed_core.runlog import McapRecorder, read_run
from weed_core.runlog.compare import compare_run, compare_runs
from weed_core.sim import run as simulate

REPO = Path(__file__).resolve().parents[2]
FINALE = json.loads((REPO / "missions" / "mod-finale.mission.json").read_text())


def _log(path: Path, seed: int) -> Path:
    """Simulate the finale with ``seed`` into ``path`` (replacing what is there)."""
    recorder = McapRecorder(path)
    try:
        simulate(Mission.model_validate(FINALE), seed=seed, recorder=recorder)
    finally:
        recorder.close()
    return path


# A simulated run, as the store has it: its log is read without the topics no view draws.
SIMULATED = {"id": "run", "status": "completed"}


def _logged(folder: Path, mission: dict[str, Any], seed: int) -> tuple[Store, dict[str, Any]]:
    """A store holding ``mission`` and one completed run of it, whose log is in ``folder``."""
    store = Store(folder / "weed.db")
    row = store.create_mission(mission)
    run = store.create_run(row.id, row.revision, seed)
    store.finish_run_if_active(run["id"], "completed")
    path = folder / f"{run['id']}.mcap"
    recorder = McapRecorder(path)
    try:
        simulate(Mission.model_validate(mission), seed=seed, recorder=recorder)
    finally:
        recorder.close()
    return store, {**store.get_run(run["id"]), "path": path}


# The other missions' events (avoidance, scans) make other views; they simulate a few seconds.
@pytest.mark.parametrize(
    "name",
    [
        "mod-finale",
        pytest.param("mod-qe3-village", marks=pytest.mark.slow),
        pytest.param("mod-qe1-road-scans", marks=pytest.mark.slow),
    ],
)
def test_each_cached_view_is_the_bytes_of_the_readable_view_of_the_whole_log(
    name: str, tmp_path: Path
) -> None:
    mission = json.loads((REPO / "missions" / f"{name}.mission.json").read_text())
    store, run = _logged(tmp_path, mission, 7)
    path = run["path"]
    data = read_run(path)  # every topic
    runviewcache.prepare(store, run["id"], path)  # what the completion hook makes
    try:
        assert runviewcache.trajectory(store, run, path, 0.5) == json_bytes(
            runviews.trajectory_geojson(data, mission, 0.5)
        )
        assert runviewcache.series(run, path, 2000) == json_bytes(runviews.series(data, 2000))
        assert runviewcache.track(run, path, 5000) == json_bytes(runviews.track(data, 5000))
        assert runviewcache.comparison(store, run, path, None) == json_bytes(
            json_safe(compare_run(data, mission))
        )
        # Other parameters are other answers, made on demand.
        assert runviewcache.series(run, path, 50) == json_bytes(runviews.series(data, 50))
        assert json.loads(runviewcache.series(run, path, 50))["points"] == 50
        # Beside a second run (here itself), as the comparison panel asks.
        assert runviewcache.comparison(store, run, path, None, (run, path)) == json_bytes(
            json_safe(compare_runs(data, data, mission))
        )
        part = runfiles.load_for_views(path, run)
        assert runimages.list_images(path, part, "/i") == runimages.list_images(path, data, "/i")
    finally:
        store.close()


def test_an_imported_runs_views_follow_its_missions_new_revision(tmp_path: Path) -> None:
    from weed_core.records import GpsFix, RunHeader

    store = Store(tmp_path / "weed.db")
    try:
        mission_id = store.create_mission(FINALE).id
        # A robot's log without a mission, imported under the finale: it draws the current
        # revision's routes.
        path = tmp_path / "robot.mcap"
        lat0, lon0 = FINALE["origin"]["lat"], FINALE["origin"]["lon"]
        with McapRecorder(path) as rec:
            rec.begin(RunHeader({}, {}, seed=0, origin_lat=lat0, origin_lon=lon0, source="robot"))
            for i in range(40):
                rec.gps(
                    GpsFix(
                        t_s=i * 0.5,
                        lat=lat0,
                        lon=lon0 + i * 2e-5,
                        x_m=i * 1.4,
                        y_m=0.0,
                        sigma_m=2.0,
                    )
                )
            rec.end({"status": "completed"})
        store.create_run(mission_id, None, None, status="imported", ident="imported")
        run = store.get_run("imported")

        def route_names() -> list[str]:
            fc = json.loads(runviewcache.trajectory(store, run, path, 0.5))
            return [
                f["properties"]["name"]
                for f in fc["features"]
                if f["properties"]["role"] == "route"
            ]

        assert route_names()[0] == FINALE["routes"][0]["name"]
        renamed = json.loads(json.dumps(FINALE))
        renamed["routes"][0]["name"] = "renamed primary"
        store.save_mission(mission_id, 1, renamed)
        assert route_names()[0] == "renamed primary"
    finally:
        store.close()


def test_a_log_replaced_in_place_is_read_again(tmp_path: Path) -> None:
    path = tmp_path / "replaced.mcap"
    _log(path, 1)
    first = runviewcache.series(SIMULATED, path, 2000)
    time.sleep(0.01)  # a modification time of its own even on a coarse clock
    _log(path, 2)
    second = runviewcache.series(SIMULATED, path, 2000)
    assert second != first
    assert second == json_bytes(runviews.series(read_run(path), 2000))
    runviewcache.forget(path)
    assert runviewcache.series(SIMULATED, path, 2000) == second


def test_callers_that_ask_at_once_parse_the_log_once(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = _log(tmp_path / "once.mcap", 3)
    parses: list[Path] = []
    real = runfiles.read_log

    def counted(p: Path, topics: frozenset[str] | None = None) -> Any:
        parses.append(p)
        return real(p, topics)

    monkeypatch.setattr(runfiles, "read_log", counted)
    start = threading.Barrier(6)
    answers: list[bytes] = []

    def ask(view: str) -> None:
        start.wait()
        answers.append(
            runviewcache.series(SIMULATED, path, 2000)
            if view == "series"
            else runviewcache.track(SIMULATED, path, 800)
        )

    threads = [threading.Thread(target=ask, args=(v,)) for v in ["series", "track"] * 3]
    for t in threads:
        t.start()
    for t in threads:
        t.join(60)
    assert parses == [path]
    assert len(answers) == 6 and len(set(answers)) == 2


def test_once_cache_shares_a_failure_keeps_nothing_and_evicts_the_oldest() -> None:
    cache: OnceCache[str, int] = OnceCache(2)
    calls: list[str] = []
    gate = threading.Event()

    def fail() -> int:
        calls.append("fail")
        gate.wait(5)
        raise ValueError("broken log")

    errors: list[BaseException] = []

    def ask() -> None:
        try:
            cache.get("a", fail)
        except ValueError as exc:
            errors.append(exc)

    threads = [threading.Thread(target=ask) for _ in range(4)]
    for t in threads:
        t.start()
    time.sleep(0.2)  # all four are in: one makes, three wait
    gate.set()
    for t in threads:
        t.join(5)
    assert calls == ["fail"] and len(errors) == 4 and cache.peek("a") is None
    assert cache.get("a", lambda: 1) == 1  # tried again, kept this time
    cache.get("b", lambda: 2)
    cache.get("a", lambda: 9)  # a hit: "a" is now the most recent
    cache.get("c", lambda: 3)
    assert cache.peek("b") is None and cache.peek("a") == 1 and len(cache) == 2


@pytest.mark.slow
def test_views_after_a_restart_are_those_before_it(tmp_path: Path) -> None:
    data_dir = tmp_path / "data"
    reads = ["trajectory", "series?max_points=2000", "track", "comparison"]
    server = start_server(data_dir, env={"WEED_LOAD_EXAMPLES": "0"})
    try:
        with httpx.Client(base_url=server.url, timeout=60) as c:
            mid = c.post("/api/missions", json=FINALE).json()["id"]
            done = wait_run(c, start_run(c, mid, seed=11), timeout_s=120)
            assert done["status"] == "completed", done
            before = {v: c.get(f"/api/runs/{done['id']}/{v}") for v in reads}
    finally:
        server.stop()
    assert all(r.status_code == 200 for r in before.values()), before
    assert all(r.headers["content-type"] == "application/json" for r in before.values())
    server = start_server(data_dir, env={"WEED_LOAD_EXAMPLES": "0"})
    try:
        with httpx.Client(base_url=server.url, timeout=60) as c:
            after = {v: c.get(f"/api/runs/{done['id']}/{v}") for v in reads}
            # A route the plan does not have: the log was read, the plan is what is wrong.
            bad = c.get(f"/api/runs/{done['id']}/comparison", params={"route": "nope"})
    finally:
        server.stop()
    assert bad.status_code == 422 and "no route 'nope'" in bad.text, bad.text
    assert "cannot be read" not in bad.text
    assert {v: r.content for v, r in after.items()} == {v: r.content for v, r in before.items()}
    data = read_run(data_dir / "runs" / f"{done['id']}.mcap")
    assert after["series?max_points=2000"].json() == runviews.series(data, 2000)
    assert (
        after["comparison"].json()["waypoints_reached"]
        == (compare_run(data, FINALE)["waypoints_reached"])
    )
