"""``weed validate``, ``weed convert``, ``weed info`` and ``weed schema``: mission files."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from weed_core.mission.checks import check_mission, estimate_mission
from weed_core.mission.errors import MissionError
from weed_core.mission.formats import (
    FORMATS,
    ImportOptions,
    ImportResult,
    format_for_filename,
    import_mission,
    load_mission,
    write_mission,
)
from weed_core.mission.formats.merge import merge_import

_POLYGONS_HELP = (
    "what a polygon without a weed role becomes (GeoJSON, KML): a known obstacle (default), "
    "a no-go area, or the geofence (the first polygon)"
)
_POINTS_HELP = (
    "what the points of a file holding only points become (GPX, KML, GeoJSON): a route "
    "through them in file order (default) or points of interest"
)


def _add_import_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--polygons",
        choices=("obstacle", "nogo", "geofence"),
        default="obstacle",
        help=_POLYGONS_HELP,
    )
    p.add_argument("--points", choices=("route", "poi"), default="route", help=_POINTS_HELP)


def register(sub: Any) -> None:
    """Add the mission-file sub-commands."""
    p: argparse.ArgumentParser = sub.add_parser(
        "validate", help="check mission files; one line per problem (file: item: field: message)"
    )
    p.add_argument("files", nargs="+", metavar="FILE")
    _add_import_options(p)
    p.set_defaults(func=run_validate)

    p = sub.add_parser(
        "convert",
        help="convert a mission between formats (by extension): "
        + ", ".join(ext for f in FORMATS.values() for ext in f.extensions),
    )
    p.add_argument("input", metavar="IN")
    p.add_argument("output", metavar="OUT")
    _add_import_options(p)
    p.add_argument(
        "--into",
        metavar="MISSION",
        help="merge what IN holds (areas, points, routes as backups) into this mission file "
        "and write the result to OUT, instead of converting IN alone",
    )
    p.set_defaults(func=run_convert)

    p = sub.add_parser("info", help="routes, lengths, time estimate and warnings of a mission")
    p.add_argument("file", metavar="FILE")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    _add_import_options(p)
    p.set_defaults(func=run_info)

    p = sub.add_parser("schema", help="print the mission JSON Schema (or --write the file)")
    p.add_argument("--write", action="store_true", help="regenerate the committed schema file")
    p.set_defaults(func=run_schema)


def _load(path: str, args: argparse.Namespace) -> ImportResult:
    data = Path(path).read_bytes() if Path(path).is_file() else None
    if data is None:
        raise MissionError.single(path, "file", "", "no such file")
    options = ImportOptions(
        polygons=getattr(args, "polygons", "obstacle"), points=getattr(args, "points", "route")
    )
    return import_mission(data, path, options)


def run_validate(args: argparse.Namespace) -> int:
    """Validate every file; exit 1 when any has a problem."""
    failed = False
    for path in args.files:
        try:
            result = _load(path, args)
        except MissionError as exc:
            failed = True
            for problem in exc.problems:
                print(problem)
            continue
        m = result.mission
        waypoints = sum(len(r.waypoints) for r in m.routes)
        pois = f", {len(m.points_of_interest)} points of interest" if m.points_of_interest else ""
        print(
            f"{path}: ok ({result.format}, {len(m.routes)} routes, {waypoints} waypoints{pois}"
            f"{f', {len(result.notes)} changes on import' if result.notes else ''})"
        )
        for change in result.notes:
            print(f"{path}: {change}")
        # A speed the robot cannot drive is valid (it drives its maximum) but never silent,
        # as an import's clamp note is not.
        for w in check_mission(m):
            if w.code == "speed_above_max":
                print(f"{path}: {w.item}: {w.field}: {w.message}")
    return 1 if failed else 0


def run_convert(args: argparse.Namespace) -> int:
    """Convert IN to OUT; list what the output format could not keep."""
    target = format_for_filename(args.output)
    if target is None:
        known = ", ".join(ext for f in FORMATS.values() for ext in f.extensions)
        print(f"{args.output}: unknown output format; use one of {known}", file=sys.stderr)
        return 2
    try:
        result = _load(args.input, args)
        if args.into:
            result = merge_import(load_mission(args.into), result, args.input)
    except MissionError as exc:
        for problem in exc.problems:
            print(problem, file=sys.stderr)
        return 1
    for change in result.notes:
        print(f"{args.input}: {change}", file=sys.stderr)
    out = write_mission(result.mission, target.name)
    Path(args.output).write_bytes(out.data)
    for what in out.dropped:
        print(f"{args.output}: {what}", file=sys.stderr)
    print(f"wrote {args.output} ({target.name}, {len(out.data)} bytes)")
    return 0


def run_info(args: argparse.Namespace) -> int:
    """Print a mission's routes, lengths, time estimate and warnings."""
    try:
        result = _load(args.file, args)
    except MissionError as exc:
        for problem in exc.problems:
            print(problem, file=sys.stderr)
        return 1
    mission = result.mission
    estimate = estimate_mission(mission)
    warnings = check_mission(mission)
    if args.json:
        doc = {
            "name": mission.name,
            "format": result.format,
            "routes": [
                {
                    "id": r.id,
                    "priority": i,
                    "waypoints": len(r.waypoints),
                    "scans": sum(1 for w in r.waypoints if w.scan is not None),
                    "distance_m": e.distance_m,
                    "from_origin_m": e.from_origin_m,
                    "time_s": e.total_time_s,
                }
                for i, (r, e) in enumerate(zip(mission.routes, estimate.routes, strict=True))
            ],
            "points_of_interest": len(mission.points_of_interest),
            "changes": [c.as_dict() for c in result.notes],
            "estimated_time_s": estimate.total_time_s,
            "time_budget_s": estimate.budget_s,
            "warnings": [
                {
                    "code": w.code,
                    "severity": w.severity,
                    "route": w.route,
                    "waypoint": w.waypoint,
                    "item": w.item,
                    "field": w.field,
                    "message": w.message,
                    "lat": w.lat,
                    "lon": w.lon,
                }
                for w in warnings
            ],
        }
        print(json.dumps(doc, indent=2))
        return 0
    print(f"{mission.name} ({result.format}) at {mission.origin.lat:.6f}, {mission.origin.lon:.6f}")
    for i, (route, est) in enumerate(zip(mission.routes, estimate.routes, strict=True)):
        role = "primary" if i == 0 else f"backup {i}"
        scans = sum(1 for w in route.waypoints if w.scan is not None)
        print(
            f"  {role} {_named(route.name, route.id)}: {len(route.waypoints)} waypoints, "
            f"{scans} scans, "
            f"{est.distance_m:.0f} m, {est.total_time_s:.0f} s "
            f"(drive {est.drive_time_s:.0f}, pauses {est.pause_time_s:.0f}, "
            f"scans {est.scan_time_s:.0f})"
            + (f"; starts {est.from_origin_m:.0f} m from home" if est.from_origin_m >= 0.5 else "")
        )
    w = mission.world
    print(
        f"  known: {len(mission.obstacles)} obstacles, {len(mission.nogo)} no-go areas, "
        f"geofence {'yes' if mission.geofence else 'no'}; world: {len(w.obstacles)} obstacles, "
        f"{len(w.hazards)} hazards, {len(w.targets)} targets"
    )
    print(
        f"  estimate {estimate.total_time_s:.0f} s of a {estimate.budget_s:.0f} s budget "
        f"({100 * estimate.budget_fraction:.0f}%)"
    )
    if mission.points_of_interest:
        print(f"  {len(mission.points_of_interest)} points of interest (not driven to)")
    for change in result.notes:
        print(f"  {change}")
    for warning in warnings:
        print(f"  {warning}")  # "error: ..." or "warning: ...", names with ids in brackets
    if not warnings:
        print("  no warnings")
    return 0


def _named(name: str, item_id: str) -> str:
    """Name an item as the user sees it, with its id in brackets when the two differ."""
    return f"{name!r} ({item_id})" if name and name != item_id else repr(item_id)


def run_schema(args: argparse.Namespace) -> int:
    """Print the schema, or write the committed file."""
    from weed_core.mission.schema import schema_text, write_schema

    if args.write:
        print(write_schema())
    else:
        sys.stdout.write(schema_text())
    return 0
