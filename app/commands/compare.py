"""``weed compare LOG``: how a run (simulated or a robot's log) followed its plan."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any


def register(sub: Any) -> None:
    """Add the ``compare`` sub-command."""
    p: argparse.ArgumentParser = sub.add_parser(
        "compare",
        help="compare a run with its plan: cross-track error, time per leg, stops, zig-zag",
    )
    p.add_argument("log", help="the run log (any log weed replay reads)")
    p.add_argument(
        "--mission", metavar="FILE", help="the plan (any mission file); default: the log's own"
    )
    p.add_argument("--route", help="route id or index to compare with (default: the primary)")
    p.add_argument("--topics", metavar="ROLE=TOPIC", help="ROS logs: as for weed replay")
    p.add_argument(
        "--typestore", metavar="DISTRO", help="ROS 2 bags without definitions: as for weed replay"
    )
    p.add_argument(
        "--with",
        dest="other",
        metavar="LOG",
        help="a second run of the mission (e.g. its simulation), compared side by side",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def _mission(args: argparse.Namespace, data: Any) -> dict[str, Any]:
    if args.mission:
        from weed_core.mission.errors import MissionError
        from weed_core.mission.formats import import_mission

        path = Path(args.mission)
        try:
            result = import_mission(path.read_bytes(), path.name)
        except OSError as exc:
            raise ValueError(f"{path}: {exc.strerror or exc}") from exc
        except MissionError as exc:
            raise ValueError(str(exc)) from exc
        body: dict[str, Any] = result.mission.model_dump(mode="json")
        return body
    if not data.info.mission or not data.info.mission.get("routes"):
        raise ValueError("the log carries no mission: give the plan with --mission FILE")
    mission: dict[str, Any] = data.info.mission
    return mission


def _fmt(v: Any, unit: str = "") -> str:
    return "-" if v is None else f"{v:g}{unit}"


def _text(c: dict[str, Any], title: str) -> list[str]:
    x, z, s = c["cross_track_m"], c["zigzag"], c["stops"]
    by = "as the robot judged" if c["reached_by"] == "executive" else "on the track"
    routes = "; ".join(
        f"{st['route']['id'] or st['route']['index']} from waypoint {st['first_waypoint']}: "
        f"{st['waypoints_reached']}/{st['waypoints']} reached"
        for st in c["stretches"]
    )
    lines = [
        f"{title}: {routes} ({by}; {c['waypoints_reached_on_track']} within "
        f"{_fmt(c['waypoint_radius_m'], ' m')} on the track), {_fmt(c['distance_m'], ' m')} "
        f"driven of {_fmt(c['planned_m'], ' m')} planned in {_fmt(c['duration_s'], ' s')}",
        f"  cross-track error: mean {_fmt(x['mean'], ' m')}, p95 {_fmt(x['p95'], ' m')}, "
        f"max {_fmt(x['max'], ' m')}",
        f"  zig-zag: {_fmt(z['index_deg'], ' deg')} RMS course error, "
        f"{_fmt(z['crossings_per_100m'])} crossings per 100 m",
        f"  stops: {s['count']} ({_fmt(s['total_s'], ' s')})",
        "  leg  route      from -> to   length m   time s   xte mean/max m   zig-zag deg",
    ]
    for leg in c["legs"]:
        xl = leg["cross_track_m"]
        lines.append(
            f"  {leg['number']:>3}  {leg['route']!s:<10} {leg['from']!s:>6} -> {leg['to']!s:<3}"
            f" {leg['length_m']:>9.1f}"
            f" {'unfin.' if leg.get('unfinished') else _fmt(leg['time_s']):>8}"
            f" {_fmt(xl['mean']):>8}/{_fmt(xl['max']):<7}"
            f" {_fmt(leg['zigzag_deg']):>8}"
        )
    return lines


def run(args: argparse.Namespace) -> int:
    """Print the comparison (text or JSON); exit 2 on a log or mission that cannot be read."""
    from app.commands.replay import load_any_log
    from weed_core.runlog.compare import CompareError, compare_run, compare_runs

    try:
        data = load_any_log(Path(args.log), args.topics, args.typestore)
        mission = _mission(args, data)
        if args.other:
            other = load_any_log(Path(args.other))
            out = compare_runs(data, other, mission, route=args.route)
        else:
            out = compare_run(data, mission, route=args.route)
    except (ValueError, CompareError) as exc:
        print(f"weed compare: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(out))
        return 0
    if args.other:
        lines = _text(out["run"], args.log) + _text(out["other"], args.other)
        d, dep = out["divergence_m"], out["departs"]
        lines.append(
            f"divergence of {args.log} from {args.other}: mean {_fmt(d['mean'], ' m')}, "
            f"max {_fmt(d['max'], ' m')}"
        )
        if dep:
            lines.append(
                f"  departs at t = {dep['t_s']} s, ({dep['lat']}, {dep['lon']}), "
                f"{dep['distance_m']} m from the other track"
            )
    else:
        lines = _text(out, args.log)
    print("\n".join(lines))
    return 0
