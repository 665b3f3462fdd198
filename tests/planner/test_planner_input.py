"""Bad planning input is refused with a message naming the item; progress and cancel work."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest
from mission_samples import box, ll
from planner_maps import mission
from shapely.geometry import LineString

from weed_core.mission.model import Mission
from weed_core.planner import PlanCancelled, PlanError, PlanOptions, plan_mission
from weed_core.planner.backups import Stretch, detour, overlap_share
from weed_core.planner.geometry import build_geometry

FAST = PlanOptions(candidates=1, backups=0, scan_points=40, solver_time_s=0.3)


def _error(m: Mission, options: PlanOptions = FAST) -> PlanError:
    with pytest.raises(PlanError) as info:
        plan_mission(m, options)
    return info.value


def test_start_inside_a_building_names_it() -> None:
    err = _error(mission([(0, 0, 20, 20)], interest=[("a", 80, 80, 20, 20, 1.0)]))
    assert (err.item, err.field) == ("origin", "lat/lon")
    assert "inside obstacle 'house-0'" in err.message


def test_home_walled_in_has_no_reachable_free_space() -> None:
    walls = [(0, 30, 70, 6), (0, -30, 70, 6), (30, 0, 6, 70), (-30, 0, 6, 70)]
    err = _error(mission(walls, interest=[("a", 120, 120, 30, 30, 1.0)]))
    assert (err.item, err.field) == ("origin", "lat/lon")
    assert "no candidate scan point is reachable from home" in err.message


def test_budget_shorter_than_the_drive_to_the_nearest_scan_point() -> None:
    m = mission(interest=[("far", 180, 180, 20, 20, 1.0)], fence=(100, 100, 400, 400))
    err = _error(m, PlanOptions(candidates=1, backups=0, budget_s=60, scan_points=20))
    assert (err.item, err.field) == ("settings", "time_budget_s")
    assert "nearest scan point takes" in err.message and "54 s budget" in err.message


def test_interest_area_outside_the_geofence_names_it() -> None:
    err = _error(mission(interest=[("farm", 600, 0, 40, 40, 2.0)]))
    assert err.item == "interest area 'farm'" and err.field == "points"
    assert "outside the survey area and geofence" in err.message


def test_ten_thousand_buildings_are_refused_before_any_geometry() -> None:
    grid = [(-1000 + 20 * (k % 100), -1000 + 20 * (k // 100), 5, 5) for k in range(10_000)]
    doc = mission().model_dump(mode="json")
    doc["obstacles"] = [
        {"id": f"b{k}", "points": [p.model_dump() for p in box(*b)]} for k, b in enumerate(grid)
    ]
    doc["geofence"] = {"points": [p.model_dump() for p in box(0, 0, 2100, 2100)]}
    m = Mission.model_validate(doc)
    started = time.perf_counter()
    err = _error(m)
    assert time.perf_counter() - started < 2.0
    assert err.item == "obstacles" and "10000 known obstacles" in err.message


def test_options_out_of_range_name_the_option() -> None:
    m = mission(interest=[("a", 50, 50, 20, 20, 1.0)])
    assert _error(m, PlanOptions(reserve_fraction=1.5)).field == "reserve_fraction"
    assert _error(m, PlanOptions(candidates=0)).field == "candidates"
    assert _error(m, PlanOptions(target_class="tank")).field == "target_class"


def test_survey_end_inside_a_building_names_the_survey_end() -> None:
    m = mission([(80, 0, 20, 20)], survey={"end": ll(80, 0).model_dump()})
    err = _error(m)
    assert (err.item, err.field) == ("survey", "end") and "house-0" in err.message


def test_progress_rises_to_one_and_cancel_stops_the_plan() -> None:
    m = mission([(40, 40, 10, 10)], interest=[("a", 60, 60, 40, 40, 1.0)])
    seen: list[tuple[float, str]] = []
    result = plan_mission(m, FAST, progress=lambda f, msg: seen.append((f, msg)))
    fractions = [f for f, _ in seen]
    assert fractions == sorted(fractions) and fractions[-1] == 1.0 and len(seen) >= 6
    assert result.best.scan_points >= 1

    cancel = threading.Event()

    def stop_at_graph(fraction: float, message: str) -> None:
        if message == "visibility graph":
            cancel.set()

    with pytest.raises(PlanCancelled) as info:
        plan_mission(m, FAST, progress=stop_at_graph, cancel=cancel)
    assert "cancelled" in str(info.value)


def test_overlap_is_the_share_of_length_inside_the_corridor() -> None:
    corridor = LineString([(0, 0), (100, 0)]).buffer(10)
    half_in = np.array([[50.0, 0.0], [50.0, 40.0]])  # 10 m of 40 m inside
    assert overlap_share(half_in, corridor) == pytest.approx(0.25)
    assert overlap_share(np.array([[0.0, 50.0], [100.0, 50.0]]), corridor) == 0.0


def test_detour_round_a_straight_stretch_stays_out_of_its_middle() -> None:
    geom = build_geometry(mission(fence=(0, 0, 600, 600)), 1.3)
    stretch = Stretch(0, 1, np.array([[-150.0, 0.0], [150.0, 0.0]]))
    path = detour(geom, stretch, 25.0, 6.0, None)
    assert path is not None
    line = LineString(path)
    core = LineString([(-120, 0), (120, 0)]).buffer(24.0, cap_style="flat")
    assert line.intersection(core).length < 1.0  # never inside the blocked middle
    assert np.allclose(path[0], [-150, 0]) and np.allclose(path[-1], [150, 0])
    assert np.abs(path[:, 1]).max() >= 25.0  # it went round the corridor
