"""Plan a mission: where to look, how to get there, which backups, and which plan to trust.

:func:`plan_mission` is the entry point for the command line and the HTTP job. It builds the
map (:mod:`.geometry`), the interest cells and candidate scan points (:mod:`.candidates`), the
visibility graph and the shortest legs' times between every pair (:mod:`.visibility`), then
per candidate plan (a reserve and a solver seed) the orienteering selection
(:mod:`.selection`), the routes (:mod:`.routes`) and the backups (:mod:`.backups`). Each
candidate is checked with the mission's own estimate and checks; the chosen one is the best
coverage within the budget (or, after :func:`weed_core.planner.evaluate.evaluate_candidates`,
the best expected targets within a success floor).

Progress goes to ``progress(fraction, message)``; ``cancel.is_set()`` is polled between stages
and inside the long ones, and raises :class:`PlanCancelled`.
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any

import numpy as np
import numpy.typing as npt
from shapely.geometry import LineString

from weed_core.mission.checks import check_mission
from weed_core.mission.estimate import estimate_mission, mission_config
from weed_core.mission.model import SURVEY_TARGET_SIZES, Mission, Scan, Survey
from weed_core.planner.backups import overlap_share, plan_backups
from weed_core.planner.candidates import (
    Candidates,
    Cells,
    choose_candidates,
    identification_range_m,
    interest_cells,
)
from weed_core.planner.errors import PlanCancelled, PlanError
from weed_core.planner.geometry import PlanGeometry, build_geometry
from weed_core.planner.result import (
    BackupInfo,
    CancelFlag,
    PlanCandidate,
    PlanOptions,
    PlanResult,
    ProgressFn,
)
from weed_core.planner.routes import (
    backup_route,
    merge_close_stops,
    primary_route,
    primary_stops,
    stretches,
)
from weed_core.planner.selection import select_scans
from weed_core.planner.visibility import VisibilityGraph, build_visibility, shortest_paths
from weed_core.robot.config import RobotConfig

F64 = npt.NDArray[np.float64]
MAX_SCAN_POINTS = 1000  # the solver takes at most 2000 nodes
MAX_CANDIDATE_PLANS = 12
MAX_BACKUPS = 8


class _Stages:
    """Report progress and poll the cancel flag."""

    def __init__(self, progress: ProgressFn | None, cancel: CancelFlag | None) -> None:
        self.progress, self.cancel = progress, cancel

    def cancelled(self) -> bool:
        return self.cancel is not None and self.cancel.is_set()

    def at(self, fraction: float, message: str) -> None:
        if self.cancelled():
            raise PlanCancelled(message)
        if self.progress is not None:
            self.progress(min(1.0, max(0.0, fraction)), message)


def _check_options(options: PlanOptions, budget_s: float, reserve: float, target: str) -> None:
    if target not in SURVEY_TARGET_SIZES:
        known = ", ".join(SURVEY_TARGET_SIZES)
        raise PlanError("options", "target_class", f"{target!r} is not one of {known}")
    if not budget_s > 0:
        raise PlanError("options", "budget_s", f"{budget_s} s: the budget must be positive")
    if not 0.0 <= reserve < 1.0:
        raise PlanError("options", "reserve_fraction", f"{reserve}: must be in [0, 1)")
    limits = (
        ("backups", options.backups, 0, MAX_BACKUPS),
        ("candidates", options.candidates, 1, MAX_CANDIDATE_PLANS),
        ("scan_points", options.scan_points, 1, MAX_SCAN_POINTS),
    )
    for name, value, low, high in limits:
        if not low <= value <= high:
            raise PlanError("options", name, f"{value}: must be between {low} and {high}")
    if options.margin_m < 0 or options.corridor_m <= 0 or options.solver_time_s <= 0:
        raise PlanError("options", "margin_m", "margin >= 0, corridor and solver time > 0")


def leg_times_s(length_m: F64, speed_mps: float, accel_mps2: float) -> F64:
    """Vectorised :func:`weed_core.mission.estimate.leg_time_s` (trapezoid, stop to stop)."""
    cruise = length_m >= speed_mps * speed_mps / accel_mps2
    return np.where(
        cruise,
        length_m / speed_mps + speed_mps / accel_mps2,
        2.0 * np.sqrt(np.maximum(length_m, 0.0) / accel_mps2),
    )


def _variants(options: PlanOptions, reserve: float) -> list[tuple[str, float, int]]:
    """Return (label, reserve, seed) of each candidate plan: more reserve, then other seeds."""
    out = []
    extra = (0.0, 0.05, 0.1, 0.15)
    for k in range(options.candidates):
        r = min(0.9, reserve + extra[k % len(extra)])
        seed = options.seed + k // len(extra)
        out.append((f"reserve {100 * r:.0f}%, seed {seed}", r, seed))
    return out


def _endpoint(mission: Mission, geom: PlanGeometry) -> tuple[tuple[float, float], bool]:
    """Return the end point (local) and whether it is home; PlanError when it is not free."""
    if not geom.is_free(0.0, 0.0):
        why = geom.where_blocked(0.0, 0.0)
        raise PlanError(
            "origin", "lat/lon", f"home (the mission origin) {why}: move it to open ground"
        )
    survey = mission.survey
    if survey is None or survey.end is None:
        return (0.0, 0.0), True
    end = geom.local(survey.end)
    if not geom.is_free(*end):
        why = geom.where_blocked(*end)
        raise PlanError("survey", "end", f"the end point {why}: move it to open ground")
    return end, end == (0.0, 0.0)


def plan_mission(
    mission: Mission,
    options: PlanOptions | None = None,
    *,
    progress: ProgressFn | None = None,
    cancel: CancelFlag | None = None,
    config: RobotConfig | None = None,
) -> PlanResult:
    """Plan the mission's survey; return the candidate plans with the chosen one marked."""
    started = time.perf_counter()
    options = options or PlanOptions()
    stages = _Stages(progress, cancel)
    cfg = mission_config(mission, config)
    survey = mission.survey or Survey()
    target = options.target_class or survey.target_class
    budget = float(options.budget_s or mission.settings.time_budget_s)
    reserve = (
        survey.reserve_fraction if options.reserve_fraction is None else options.reserve_fraction
    )
    _check_options(options, budget, reserve, target)
    speed = options.speed if options.speed is not None else mission.primary.speed
    speed_mps = mission.primary.model_copy(update={"speed": speed})
    v = mission.route_speed_mps(speed_mps, cfg.conservative_speed_mps, cfg.maximum_speed_mps)
    accel = cfg.max_body_accel_mps2
    radius = cfg.pivot_radius_m + cfg.module_track_m / 2.0
    spacing = options.spacing_m
    if spacing is None:
        spacing = 1.0 if mission.settings.perfect_sensing else 3.0 * cfg.gps.sigma_m
    stages.at(0.0, "map")
    geom = build_geometry(mission, radius + options.margin_m)
    end_xy, end_is_home = _endpoint(mission, geom)
    stages.at(0.05, "interest cells")
    range_m = identification_range_m(cfg.camera, target)
    cells = interest_cells(mission, geom, range_m)
    reach = v * budget * (1.0 - reserve) / 4.0
    stages.at(0.1, "candidate scan points")
    cands = choose_candidates(
        geom, cells, range_m, options.scan_points, (0.0, 0.0), reach, stages.cancelled
    )
    terminals = [(0.0, 0.0)] + ([] if end_is_home else [end_xy])
    first = len(terminals)
    stages.at(0.3, "visibility graph")
    graph = build_visibility(
        geom.free,
        geom.blocked,
        np.array(terminals + [tuple(p) for p in cands.xy]),
        spacing,
        stages.cancelled,
    )
    stages.at(0.45, "shortest legs")
    cost, pred = shortest_paths(graph, lambda length: leg_times_s(length, v, accel))
    scan = Scan()
    _check_reachable(cost, first, scan.duration_s, budget * (1.0 - reserve))
    out: list[PlanCandidate] = []
    variants = _variants(options, reserve)
    for k, (label, r, seed) in enumerate(variants):
        stages.at(0.5 + 0.45 * k / len(variants), f"candidate plan {k + 1} of {len(variants)}")
        out.append(
            _candidate(
                mission,
                options,
                geom,
                graph,
                pred,
                cost,
                cands,
                cells,
                cfg,
                (label, r, seed),
                budget,
                scan,
                speed,
                end_is_home,
                spacing,
                stages,
            )
        )
    chosen = max(range(len(out)), key=lambda i: (out[i].value_covered, -out[i].estimate_s))
    stages.at(1.0, "done")
    lat, lon = geom.frame.to_geodetic_array(cands.xy[:, 0], cands.xy[:, 1])
    from weed_core.mission.model import LatLon

    points = tuple(LatLon(lat=a, lon=o) for a, o in zip(lat.tolist(), lon.tolist(), strict=True))
    return PlanResult(
        tuple(out),
        chosen,
        budget,
        cells.total,
        target,
        range_m,
        points,
        time.perf_counter() - started,
    )


def _check_reachable(cost: F64, first: int, scan_s: float, budget_s: float) -> None:
    """Refuse a plan when no scan point can be reached, or none fits in the budget."""
    end = 0 if first == 1 else 1
    there = cost[0, first:]
    back = cost[first:, end]
    if not np.isfinite(there).any():
        raise PlanError(
            "origin",
            "lat/lon",
            "no candidate scan point is reachable from home: obstacles, no-go areas or the "
            "geofence close it off",
        )
    best = float(np.min(there + scan_s + back))
    if not np.isfinite(best):
        raise PlanError("survey", "end", "no scan point connects home to the end point")
    if best > budget_s:
        raise PlanError(
            "settings",
            "time_budget_s",
            f"the nearest scan point takes {best:.0f} s (there, the scan, and on to the end), "
            f"over the {budget_s:.0f} s budget less the reserve",
        )


def _candidate(
    mission: Mission,
    options: PlanOptions,
    geom: PlanGeometry,
    graph: VisibilityGraph,
    pred: npt.NDArray[np.int32],
    cost: F64,
    cands: Candidates,
    cells: Cells,
    cfg: RobotConfig,
    variant: tuple[str, float, int],
    budget: float,
    scan: Scan,
    speed: Any,
    end_is_home: bool,
    spacing: float,
    stages: _Stages,
) -> PlanCandidate:
    """Make one candidate plan: select, route, back up, estimate and check."""
    label, reserve, seed = variant
    sel = select_scans(
        cost,
        cands,
        cells,
        scan.duration_s,
        budget * (1.0 - reserve),
        end_is_home,
        seed=seed,
        time_limit_s=options.solver_time_s,
        solver=options.solver,
    )
    first = 1 if end_is_home else 2
    stops = merge_close_stops(primary_stops(graph, pred, sel.route, first), spacing, geom)
    if len(stops) < 2:
        raise PlanError("settings", "time_budget_s", "the budget leaves no scan point to visit")
    end_name = "home" if end_is_home else "end"
    primary = primary_route(geom, stops, scan, speed, end_name)
    xy = np.array([s.xy for s in stops])
    found, notes = plan_backups(
        geom,
        stretches(stops, 4.0 * options.corridor_m),
        xy,
        options.backups,
        options.corridor_m,
        spacing,
        stages.cancelled,
    )
    routes = [primary] + [
        backup_route(geom, j + 1, b, stops, primary, speed, spacing) for j, b in enumerate(found)
    ]
    survey = (mission.survey or Survey()).model_copy(update={"reserve_fraction": reserve})
    doc = mission.model_dump(mode="json")
    doc["routes"] = [r.model_dump(mode="json") for r in routes]
    doc["survey"] = survey.model_dump(mode="json")
    doc["settings"]["time_budget_s"] = budget
    planned = Mission.model_validate(doc)
    estimate = estimate_mission(planned, cfg)
    errors = [str(w) for w in check_mission(planned, cfg) if w.severity == "error"]
    corridor = LineString(xy).buffer(options.corridor_m)
    infos = tuple(
        BackupInfo(
            r.id,
            overlap_share(
                np.array([geom.frame.to_local(w.lat, w.lon) for w in r.waypoints]), corridor
            ),
            b.reason,
            b.stretch.end - 1,
            float(np.hypot(*np.diff(b.xy, axis=0).T).sum()),
            b.detour_overlap,
        )
        for r, b in zip(routes[1:], found, strict=True)
    )
    scans = sum(1 for w in primary.waypoints if w.scan is not None)
    return PlanCandidate(
        label,
        reserve,
        seed,
        planned,
        estimate.total_time_s,
        scans,
        len(primary.waypoints),
        sel.value,
        sel.value / cells.total if cells.total > 0 else 0.0,
        infos,
        tuple(notes + errors),
    )


def with_evaluation(
    result: PlanResult, chosen: int, evaluations: list[dict[str, Any]], extra_s: float = 0.0
) -> PlanResult:
    """Return the result with each candidate's campaign figures, a new choice, the time added."""
    cands = tuple(
        replace(c, evaluation=e) for c, e in zip(result.candidates, evaluations, strict=True)
    )
    return replace(
        result, candidates=cands, chosen=chosen, plan_time_s=result.plan_time_s + extra_s
    )
