"""Done-when: `weed plan` on the finale writes a mission that validates, clears every known
obstacle and no-go area, fits its budget, and that the simulator completes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from shapely.geometry import LineString, Polygon

from tests.cli_run import weed
from tests.plan_contract import DESIGN_KEYS
from weed_core.geo import LocalFrame
from weed_core.mission.checks import check_mission
from weed_core.mission.estimate import estimate_mission, mission_config
from weed_core.mission.formats import load_mission

FINALE = Path(__file__).resolve().parents[2] / "missions" / "mod-finale.mission.json"


@pytest.mark.slow
def test_weed_plan_on_the_finale_validates_clears_fits_and_completes(tmp_path: Path) -> None:
    out = tmp_path / "planned.mission.json"
    plan = weed("plan", FINALE, "--out", out, "--json", timeout=600)
    assert plan.returncode == 0, plan.stderr
    summary = json.loads(plan.stdout)
    assert set(summary) == DESIGN_KEYS
    assert sum(c["chosen"] for c in summary["candidates"]) == 1
    assert summary["scan_points"] > 10 and 0 < summary["coverage"] <= 1

    validate = weed("validate", out)
    assert validate.returncode == 0, validate.stdout + validate.stderr
    assert "error" not in validate.stdout.lower()

    planned = load_mission(out)
    original = load_mission(FINALE)
    assert planned.obstacles == original.obstacles and planned.world == original.world
    assert [w for w in check_mission(planned) if w.severity == "error"] == []
    # Legs against the raw known obstacles and no-go areas, widened by the robot's radius,
    # computed here independently of the checks.
    cfg = mission_config(planned)
    radius = cfg.pivot_radius_m + cfg.module_track_m / 2.0
    frame = LocalFrame(planned.origin.lat, planned.origin.lon)
    areas = [
        Polygon([frame.to_local(p.lat, p.lon) for p in item.points])
        if getattr(item, "shape", "polygon") == "polygon"
        else LineString([frame.to_local(p.lat, p.lon) for p in item.points]).buffer(
            item.width_m / 2
        )
        for item in (*planned.obstacles, *planned.nogo)
    ]
    for route in planned.routes:
        xy = [frame.to_local(w.lat, w.lon) for w in route.waypoints]
        if route is planned.primary:
            xy.insert(0, (0.0, 0.0))
        path = LineString(xy).buffer(radius)
        assert not any(path.intersects(a) for a in areas), route.id
    estimate = estimate_mission(planned)
    assert estimate.total_time_s <= planned.settings.time_budget_s
    assert abs(estimate.total_time_s - summary["estimate_s"]) < 1.0
    assert len(planned.backups) == len(summary["backups"]) >= 1

    sim = weed("simulate", out, "--json", timeout=900)
    assert sim.returncode == 0, sim.stderr
    result = json.loads(sim.stdout)
    assert result["status"] == "completed", result["reason"]
    assert result["waypoints_reached"]["primary"] == len(planned.primary.waypoints)


@pytest.mark.slow
def test_an_unknown_fence_on_a_backed_up_stretch_is_passed_by_its_backup() -> None:
    """A fence across the middle of the backed-up stretch, as wide as nearly the whole corridor
    there, blocks the primary and not the backup; the simulator switches and completes."""
    import numpy as np
    from planner_maps import mission
    from planner_routes import local_xy, split_backup
    from shapely.ops import substring

    from weed_core.planner import PlanOptions, plan_mission
    from weed_core.sim import run

    m = mission(interest=[("yard", 220, 0, 30, 30, 1.0)], fence=(100, 0, 400, 300))
    result = plan_mission(m, PlanOptions(candidates=1, backups=1, target_class="person"))
    planned = result.best.mission
    (backup,) = result.best.backups
    assert backup.detour_overlap < 0.5 and backup.detour_m > 0
    stretch, _detour, _rest = split_backup(planned, backup)
    line = LineString(stretch)
    # 48 m of fence (the corridor is 50 m wide) square to the stretch at its middle, which
    # nobody told the planner.
    mid = np.array(line.interpolate(0.5, normalized=True).coords[0])
    near = np.array(substring(line, 0.5 * line.length - 1.0, 0.5 * line.length + 1.0).coords)
    d = (near[-1] - near[0]) / np.hypot(*(near[-1] - near[0]))
    ends = [mid + 24 * np.array([-d[1], d[0]]), mid - 24 * np.array([-d[1], d[0]])]
    fence_line = LineString(ends)
    cfg = mission_config(planned)
    radius = cfg.pivot_radius_m + cfg.module_track_m / 2.0
    assert LineString(local_xy(planned, planned.primary)).intersects(fence_line)
    route = next(r for r in planned.routes if r.id == backup.id)
    assert LineString(local_xy(planned, route)).distance(fence_line) > radius
    frame = LocalFrame(planned.origin.lat, planned.origin.lon)
    fence = {
        "id": "fence",
        "kind": "fence",
        "shape": "line",
        "height_m": 1.8,
        "width_m": 0.1,
        "points": [dict(zip(("lat", "lon"), frame.to_geodetic(*p), strict=True)) for p in ends],
    }
    doc = planned.model_dump(mode="json")
    doc["world"]["obstacles"] = [fence]
    blocked = type(planned).model_validate(doc)
    summary = run(blocked, seed=1).summary
    assert summary["route_switches"], summary["reason"]
    assert summary["route_switches"][0]["to"] == backup.id
    assert summary["status"] == "completed", summary["reason"]
