"""Plan comparison: cross-track error, leg times, stops and the zig-zag index on known tracks."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from tests.rosbag_util import HEADING0, ORIGIN, START, drive_messages, write_mcap_ros2
from weed_core.geo import LocalFrame
from weed_core.robot.config import RobotConfig
from weed_core.runlog import RunData, from_memory
from weed_core.runlog.compare import CompareError, compare_run
from weed_core.runlog.foreign import load_log
from weed_core.sim.recorder import MemoryRecorder, RunHeader, StateSample

NAN3, NAN6 = (math.nan,) * 3, (math.nan,) * 6


def _mission(points_xy: list[tuple[float, float]], **settings: float) -> dict[str, object]:
    frame = LocalFrame(*ORIGIN)
    wps = [dict(zip(("lat", "lon"), frame.to_geodetic(x, y), strict=True)) for x, y in points_xy]
    return {
        "origin": {"lat": ORIGIN[0], "lon": ORIGIN[1]},
        "routes": [{"id": "primary", "name": "primary", "waypoints": wps}],
        "settings": settings,
    }


def _run(t: np.ndarray, x: np.ndarray, y: np.ndarray) -> RunData:
    mem = MemoryRecorder()
    cfg = RobotConfig().model_dump(mode="json")
    mem.begin(RunHeader({}, cfg, 0, ORIGIN[0], ORIGIN[1]))
    for ti, xi, yi in zip(t.tolist(), x.tolist(), y.tolist(), strict=True):
        mem.state(
            StateSample(ti, xi, yi, 0.0, *([math.nan] * 6), NAN3, NAN3, NAN6, NAN6, 1, 1, 0, 0, "")
        )
    return from_memory(mem)


def _drive_mission() -> dict[str, object]:
    h1 = math.radians(120)
    p1 = (START[0] + 30 * math.cos(HEADING0), START[1] + 30 * math.sin(HEADING0))
    p2 = (p1[0] + 20 * math.cos(h1), p1[1] + 20 * math.sin(h1))
    return _mission([START, p1, p2])


def test_a_ros_bag_that_drives_the_plan_exactly(tmp_path: Path) -> None:
    write_mcap_ros2(tmp_path / "drive.mcap", drive_messages())
    c = compare_run(load_log(tmp_path / "drive.mcap"), _drive_mission())
    assert c["cross_track_m"]["max"] < 1e-3
    assert c["waypoints_reached"] == 3 and c["waypoints"] == 3
    # 3 m acceptance: waypoint 1 reached 27 s in, waypoint 2 at 40 + 17 s
    times = [leg["time_s"] for leg in c["legs"]]
    assert times == [pytest.approx(27.0, abs=0.15), pytest.approx(30.0, abs=0.15)]
    assert c["legs"][0]["length_m"] == pytest.approx(30.0, abs=1e-3)
    # the turn on the spot at waypoint 1 is a stop there, 10 s long (plus the 0.2 s either side
    # in which the robot, at 1 m/s, is within the stop radius of 0.3 m)
    (stop,) = c["stops"]["items"]
    assert stop["at_waypoint"] == 2 and stop["duration_s"] == pytest.approx(10.4, abs=0.15)
    assert c["zigzag"]["index_deg"] < 0.01 and c["zigzag"]["crossings_per_100m"] == 0
    assert c["distance_m"] == pytest.approx(50.0, abs=1e-3)


def test_cross_track_statistics_of_a_parallel_offset_track() -> None:
    t = np.arange(0, 101.0)
    c = compare_run(_run(t, t, np.full_like(t, 2.0)), _mission([(0, 0), (100, 0)]))
    assert c["cross_track_m"] == {"mean": 2.0, "p95": 2.0, "max": 2.0}
    # within 3 m of (100, 0) from x = 100 - sqrt(5) = 97.8: the sample at 98 s
    assert c["legs"][0]["time_s"] == 98.0


def test_zigzag_index_tells_a_weaving_robot_from_a_straight_one() -> None:
    t = np.arange(0, 1001) * 0.1
    x = t.copy()  # 1 m/s for 100 m
    weave = 0.5 * np.sin(2 * np.pi * x / 10.0)  # 0.5 m amplitude, 10 m wavelength
    mission = _mission([(0, 0), (100, 0)])
    straight = compare_run(_run(t, x, np.zeros_like(x)), mission)
    weaving = compare_run(_run(t, x, weave), mission)
    assert straight["zigzag"]["index_deg"] == 0.0 and straight["zigzag"]["crossings_per_100m"] == 0
    # slope 0.314 cos(...): RMS of atan about 12.3 deg; two crossings per wavelength
    assert weaving["zigzag"]["index_deg"] == pytest.approx(12.3, abs=1.0)
    assert weaving["legs"][0]["crossings"] == pytest.approx(19, abs=1)
    assert weaving["cross_track_m"]["max"] == pytest.approx(0.5, abs=0.01)
    assert weaving["cross_track_m"]["mean"] == pytest.approx(0.5 * 2 / np.pi, abs=0.01)


def test_a_waypoint_never_reached_leaves_its_legs_open() -> None:
    t = np.arange(0, 51.0)
    c = compare_run(_run(t, t, np.zeros_like(t)), _mission([(0, 0), (40, 0), (40, 40)]))
    assert c["waypoints_reached"] == 2
    assert c["legs"][0]["time_s"] is not None and c["legs"][1]["time_s"] is None
    # the run ended on leg 2 (it drove on past waypoint 2 to x = 50): measured over what it
    # drove of it, marked unfinished, so a failed run's last leg is not a row of dashes
    first, last = c["legs"]
    assert first["unfinished"] is False and last["unfinished"] is True
    assert last["cross_track_m"]["max"] == pytest.approx(10.0)  # (50, 0) is 10 m off the route
    assert last["crossings"] == 0


def test_a_leg_never_started_has_no_figures() -> None:
    t = np.arange(0, 31.0)
    c = compare_run(_run(t, t, np.zeros_like(t)), _mission([(0, 0), (40, 0), (40, 40)]))
    first, second = c["legs"]
    assert first["unfinished"] is True and first["time_s"] is None
    assert first["cross_track_m"]["max"] == 0.0
    assert second["unfinished"] is False and second["cross_track_m"]["max"] is None


def test_the_leg_from_the_origin_is_counted_when_the_run_starts_there() -> None:
    t = np.arange(0, 41.0)
    c = compare_run(_run(t, t, np.zeros_like(t)), _mission([(20, 0), (40, 0)]))
    assert c["legs"][0]["from"] == "origin" and c["legs"][0]["to"] == 1
    assert c["planned_m"] == pytest.approx(40.0)


def test_a_mission_without_routes_or_an_unknown_route_is_a_clear_error() -> None:
    t = np.arange(0, 5.0)
    run = _run(t, t, t)
    with pytest.raises(CompareError, match="no route to compare"):
        compare_run(run, {"routes": []})
    with pytest.raises(CompareError, match=r"no route 'backup' \(routes: primary\)"):
        compare_run(run, _mission([(0, 0), (1, 0)]), route="backup")
