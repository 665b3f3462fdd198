"""Planner benchmark on a finale-sized village: plan time, and targets found against a sweep.

    python bench/bench_planner.py [--runs 80] [--buildings 200] [--scan-points 300]

1. Speed: the whole plan (map, cells, 300 candidate scan points, visibility graph, all-pairs
   leg times, 3 candidate plans with the solver at 1 s each, backups) and, apart, the
   visibility graph plus the all-pairs shortest legs between home and the candidates. Targets:
   plan < 10 s on one core, graph + distances < 3 s. CPU time is printed beside wall time: the
   machine is shared, and CPU time is what one core spends.
2. Backups on the finale (``missions/mod-finale.mission.json``, its own options): per backup,
   DESIGN's ``overlap`` (the whole backup route's share inside the primary's corridor) and
   ``detour_overlap`` (its detour's share inside the corridor of the stretch it replaces), and
   where the metres inside come from: the detour's ends in the replaced stretch's corridor, the
   detour in other parts of the primary's corridor, and the rest of the plan after it rejoins;
   then the finale simulated with a 48 m fence across the middle of each backed-up stretch.
3. Quality: the chosen plan against a QGC-style sweep (boustrophedon transects over the
   interest areas at the identification width, legs routed round the known buildings the same
   way, cut where the estimate would pass the same budget less reserve, then home), in the same
   campaign: ``--runs`` runs with ``world.random_targets`` targets of the class drawn in the
   interest areas and ``world.unknown_obstacles``. Targets: >= 1.5x the sweep's targets
   identified, >= 90 % of runs within budget (completed: a run that reaches the budget fails;
   the summary's ``within_budget_rate`` is stricter since issue 21, the runs that completed with
   its reserve left, and a plan that spends its budget less 10 % cannot keep 20 %).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from shapely.geometry import LineString, Point
from shapely.ops import substring

sys.path.insert(0, str(Path(__file__).resolve().parent))
import itertools

from planner_village import village_mission

from weed_core.campaign import local_engine, run_campaign
from weed_core.geo import LocalFrame
from weed_core.mission.estimate import estimate_mission, mission_config
from weed_core.mission.formats import load_mission
from weed_core.mission.model import Mission
from weed_core.planner import PlanOptions, plan_mission
from weed_core.planner.candidates import (
    choose_candidates,
    identification_range_m,
    interest_cells,
)
from weed_core.planner.evaluate import campaign_spec
from weed_core.planner.geometry import build_geometry
from weed_core.planner.plan import leg_times_s
from weed_core.planner.result import PlanCandidate
from weed_core.planner.visibility import build_visibility, path_nodes, shortest_paths
from weed_core.sim import run

FINALE = Path(__file__).resolve().parents[1] / "missions" / "mod-finale.mission.json"


def _clock() -> tuple[float, float]:
    return time.perf_counter(), time.process_time()


def _since(start: tuple[float, float]) -> tuple[float, float]:
    return time.perf_counter() - start[0], time.process_time() - start[1]


def graph_timing(mission: Mission, scan_points: int) -> dict[str, Any]:
    """Time the visibility graph and all-pairs leg times over home and the candidates."""
    cfg = mission_config(mission)
    radius = cfg.pivot_radius_m + cfg.module_track_m / 2.0
    geom = build_geometry(mission, radius + 1.0)
    range_m = identification_range_m(cfg.camera, mission.survey.target_class)  # type: ignore[union-attr]
    cells = interest_cells(mission, geom, range_m)
    cands = choose_candidates(geom, cells, range_m, scan_points, (0.0, 0.0), 600.0)
    terminals = np.concatenate([[[0.0, 0.0]], cands.xy])
    v, a = cfg.conservative_speed_mps, cfg.max_body_accel_mps2
    start = _clock()
    graph = build_visibility(geom.free, geom.blocked, terminals, 6.0)
    cost, _ = shortest_paths(graph, lambda length: leg_times_s(length, v, a))
    wall, cpu = _since(start)
    return {
        "terminals": len(terminals),
        "corners": graph.n_corners,
        "edges": len(graph.edges),
        "wall_s": wall,
        "cpu_s": cpu,
        "finite_pairs": float(np.isfinite(cost).mean()),
    }


def sweep_mission(mission: Mission, budget_s: float) -> Mission:
    """Build the QGC-style sweep of the survey area at the identification width."""
    cfg = mission_config(mission)
    radius = cfg.pivot_radius_m + cfg.module_track_m / 2.0
    geom = build_geometry(mission, radius + 1.0)
    range_m = identification_range_m(cfg.camera, mission.survey.target_class)  # type: ignore[union-attr]
    # The camera looks ahead over 60 deg: a target abeam is identified out to range * sin 30.
    width = 2.0 * range_m * math.sin(math.radians(30.0))
    # The sweep a QGC user would draw: a survey polygon over each interest area (nearest
    # first), transects across it at the width; without interest areas, the survey area.
    areas = [geom.polygon(a.points) for a in mission.interest_areas] or [geom.survey]
    areas.sort(key=lambda poly: poly.centroid.distance(Point(0, 0)))
    points: list[tuple[float, float]] = []
    for area in areas:
        x0, y0, x1, y1 = area.intersection(geom.fence).bounds
        row = 0
        y = y0 + width / 2
        while y < y1:
            xs = np.arange(x0 + 2, x1 - 2 + 1e-9, min(50.0, max(1.0, x1 - x0 - 4)))
            xs = xs if row % 2 == 0 else xs[::-1]
            points += [(float(x), y) for x in xs if geom.is_free(float(x), y)]
            y += width
            row += 1
    terminals = np.array([(0.0, 0.0), *points])
    v, a = cfg.conservative_speed_mps, cfg.max_body_accel_mps2
    graph = build_visibility(geom.free, geom.blocked, terminals, 6.0)
    cost, pred = shortest_paths(graph, lambda length: leg_times_s(length, v, a))
    limit = budget_s
    route = [0]
    spent = 0.0
    for k in range(1, len(terminals)):
        step = cost[route[-1], k]
        if not np.isfinite(step):
            continue
        if spent + step + cost[k, 0] > limit:
            break
        spent += step
        route.append(k)
    route.append(0)
    xy: list[tuple[float, float]] = []
    for s, t in itertools.pairwise(route):
        for node in path_nodes(graph, pred, s, t)[1:]:
            xy.append((float(graph.xy[node, 0]), float(graph.xy[node, 1])))
    waypoints = []
    for x, y in xy:
        lat, lon = geom.frame.to_geodetic(x, y)
        waypoints.append({"lat": lat, "lon": lon})
    doc = mission.model_dump(mode="json")
    doc["routes"] = [{"id": "sweep", "name": "QGC-style sweep", "waypoints": waypoints}]
    return Mission.model_validate(doc)


def campaign(mission: Mission, runs: int, seed: int) -> dict[str, Any]:
    """Run the evaluation campaign (random targets, unknown obstacles) on one mission."""
    spec = campaign_spec(runs, seed, targets=20, unknown=30)
    return run_campaign(mission, spec, local_engine(1))


def backup_breakdown(cand: PlanCandidate, corridor_m: float) -> list[str]:
    """Return, per backup, its overlaps and where its metres inside the corridor come from."""
    m = cand.mission
    frame = LocalFrame(m.origin.lat, m.origin.lon)

    def xy(i: int) -> np.ndarray[Any, Any]:
        return np.array([frame.to_local(w.lat, w.lon) for w in m.routes[i].waypoints])

    primary = np.vstack([[0.0, 0.0], xy(0)])  # row k + 1 is primary waypoint k
    corridor = LineString(primary).buffer(corridor_m)
    lines = []
    for info in cand.backups:
        route = xy(next(i for i, r in enumerate(m.routes) if r.id == info.id))
        rejoin = info.rejoins_at + 1
        leave = int(np.flatnonzero(np.hypot(*(primary[:rejoin] - route[0]).T) < 0.01)[-1])
        at = int(np.flatnonzero(np.hypot(*(route - primary[rejoin]).T) < 0.01)[0])
        detour, rest = LineString(route[: at + 1]), route[at:]
        own = LineString(primary[leave : rejoin + 1]).buffer(corridor_m)
        # Of the rest of the primary's corridor: the part driven before the backup leaves
        # (a fence there stops the primary first) and the part still ahead after it rejoins.
        before = LineString(primary[: leave + 1]).buffer(corridor_m).difference(own)
        ahead = LineString(primary[rejoin:]).buffer(corridor_m).difference(own)
        rest_m = LineString(rest).length if len(rest) >= 2 else 0.0
        rest_in = LineString(rest).intersection(corridor).length if len(rest) >= 2 else 0.0
        lines.append(
            f"  {info.id} ({info.reason}, waypoints {leave}-{rejoin}): overlap "
            f"{100 * info.overlap:.0f}% of {detour.length + rest_m:.0f} m, detour_overlap "
            f"{100 * info.detour_overlap:.0f}%: detour {detour.length:.0f} m "
            f"({detour.intersection(own).length:.0f} m in the replaced stretch's corridor, "
            f"{detour.intersection(corridor.difference(own)).length:.0f} m in the rest of "
            f"the primary's: {detour.intersection(before).length:.0f} m driven before, "
            f"{detour.intersection(ahead).length:.0f} m ahead), then the plan {rest_m:.0f} m "
            f"({rest_in:.0f} m in the corridor)"
        )
    return lines


def finale_backups() -> None:
    """Plan the finale as ``weed plan`` does and print its backups' figures."""
    start = _clock()
    result = plan_mission(load_mission(FINALE))
    wall, cpu = _since(start)
    best = result.best
    print(
        f"finale: plan {wall:.2f} s wall, {cpu:.2f} s CPU, {best.scan_points} scans, "
        f"{len(best.backups)} backups"
    )
    for line in backup_breakdown(best, PlanOptions().corridor_m):
        print(line)
    for line in fenced_runs(best):
        print(line)


def fenced_runs(cand: PlanCandidate) -> list[str]:
    """Simulate the plan with, per backup, a 48 m fence square to the middle of its stretch.

    The fence is unknown to the planner and added to the mission's own world; the run shows
    whether the switch happens and the backup then completes within the budget.
    """
    m = cand.mission
    frame = LocalFrame(m.origin.lat, m.origin.lon)
    primary = np.array([(0.0, 0.0)] + [frame.to_local(w.lat, w.lon) for w in m.primary.waypoints])
    base = run(m, seed=1).summary
    lines = [f"  no fence: {base['status']} in {base['sim_time_s']:.0f} s"]
    for info in cand.backups:
        route = next(r for r in m.routes if r.id == info.id)
        first = np.array(frame.to_local(route.waypoints[0].lat, route.waypoints[0].lon))
        rejoin = info.rejoins_at + 1
        leave = int(np.flatnonzero(np.hypot(*(primary[:rejoin] - first).T) < 0.01)[-1])
        line = LineString(primary[leave : rejoin + 1])
        half = 0.5 * line.length
        near = np.array(substring(line, half - 1.0, half + 1.0).coords)
        d = (near[-1] - near[0]) / np.hypot(*(near[-1] - near[0]))
        mid, n = np.array(line.interpolate(half).coords[0]), np.array([-d[1], d[0]])
        points = [frame.to_geodetic(*(mid + k * 24.0 * n)) for k in (1, -1)]
        fence = {
            "id": f"fence-{info.id}",
            "kind": "fence",
            "shape": "line",
            "height_m": 1.8,
            "width_m": 0.1,
            "points": [{"lat": a, "lon": o} for a, o in points],
        }
        doc = m.model_dump(mode="json")
        doc["world"]["obstacles"] = [*doc["world"]["obstacles"], fence]
        out = run(Mission.model_validate(doc), seed=1).summary
        switches = " then ".join(f"{w['to']} at {w['t_s']:.0f} s" for w in out["route_switches"])
        reached = out["waypoints_reached"].get(info.id, 0)
        lines.append(
            f"  fence across {info.id}'s stretch: {out['status']} ({out['reason']}) at "
            f"{out['sim_time_s']:.0f} s, switched to {switches or 'nothing'}, {reached} of "
            f"{len(route.waypoints)} of its waypoints reached"
        )
    return lines


def main() -> int:
    """Print the planner's figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    # 80, not 20: with p10 at 0 targets, 20 runs of the same plan swing the ratio by +-0.1x
    parser.add_argument("--runs", type=int, default=80)
    parser.add_argument("--buildings", type=int, default=200)
    parser.add_argument("--scan-points", type=int, default=300)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--target", default="ied", choices=("ied", "person", "vehicle"))
    parser.add_argument("--no-campaign", action="store_true")
    parser.add_argument("--no-finale", action="store_true")
    args = parser.parse_args()
    mission = village_mission(args.buildings, seed=args.seed, target_class=args.target)
    print(
        f"village: 2 x 2 km, {len(mission.obstacles)} buildings, {len(mission.interest_areas)} "
        f"interest areas, target {mission.survey.target_class}, budget 3600 s"
    )  # type: ignore[union-attr]
    g = graph_timing(mission, args.scan_points)
    print(
        f"visibility graph + all-pairs leg times: {g['terminals']} terminals, {g['corners']} "
        f"corners, {g['edges']} edges: {g['wall_s']:.2f} s wall, {g['cpu_s']:.2f} s CPU "
        "(target < 3 s)"
    )
    start = _clock()
    result = plan_mission(mission, PlanOptions(scan_points=args.scan_points, seed=args.seed))
    wall, cpu = _since(start)
    best = result.best
    print(
        f"plan: {wall:.2f} s wall, {cpu:.2f} s CPU (target < 10 s); chosen {best.label}: "
        f"{best.scan_points} scans, estimate {best.estimate_s:.0f} s, coverage "
        f"{100 * best.coverage:.1f}%, backups "
        + ", ".join(
            f"{b.id} overlap {100 * b.overlap:.0f}%, detour_overlap {100 * b.detour_overlap:.0f}%"
            for b in best.backups
        )
    )
    if not args.no_finale:
        finale_backups()
    if args.no_campaign:
        return 0
    sweep = sweep_mission(mission, 3600 * (1 - best.reserve_fraction))
    sweep_est = estimate_mission(sweep).total_time_s
    print(f"sweep: {len(sweep.primary.waypoints)} waypoints, estimate {sweep_est:.0f} s")
    rows = []
    for name, m in (("plan", best.mission), ("sweep", sweep)):
        start = _clock()
        s = campaign(m, args.runs, args.seed)
        wall, _ = _since(start)
        rows.append((name, s))
        print(
            f"{name}: {s['runs']} runs in {wall:.0f} s: targets identified mean "
            f"{s['targets_identified_mean']:.2f} (p10 {s['targets_identified_p10']}), success "
            f"{100 * s['success_rate']:.0f}% (completed within the budget), with "
            f"{100 * s['budget_reserve_fraction']:.0f} % of it left "
            f"{100 * s['within_budget_rate']:.0f}%, "
            f"p90 {s['sim_time_s']['p90']:.0f} s"
        )
    plan_t, sweep_t = (r[1]["targets_identified_mean"] for r in rows)
    ratio = plan_t / sweep_t if sweep_t else math.inf
    print(
        f"plan / sweep targets: {ratio:.2f}x (target >= 1.5x); plan runs completed within the "
        f"budget {100 * rows[0][1]['success_rate']:.0f}% (target >= 90%)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
