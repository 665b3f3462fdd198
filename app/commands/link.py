"""``weed upload`` and ``weed download``: a mission to and from a vehicle over MAVLink."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from weed_core.mission.errors import MissionError

_ENDPOINT_HELP = (
    "MAVLink endpoint as pymavlink writes it: udpin:HOST:PORT, udpout:HOST:PORT, tcp:HOST:PORT "
    "or /dev/ttyUSB0,57600"
)
_EXIT = "Exit status: 0 done, 1 the transfer failed (nothing partial counts as done), 2 bad input."


def register(sub: Any) -> None:
    """Add the ``upload`` and ``download`` sub-commands."""
    p: argparse.ArgumentParser = sub.add_parser(
        "upload",
        help="send a mission's primary route, fences and rally points to a vehicle",
        description="Upload by the MAVLink mission protocol. " + _EXIT,
    )
    p.add_argument("mission", metavar="MISSION", help="mission file (any format weed reads)")
    p.add_argument("--link", required=True, metavar="ENDPOINT", help=_ENDPOINT_HELP)
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument(
        "--capacity",
        type=int,
        metavar="N",
        help="the most mission items the vehicle holds (ArduPilot on a Pixhawk: about 700); "
        "a longer route is refused, never cut",
    )
    _common(p)
    p.set_defaults(func=run_upload)

    p = sub.add_parser(
        "download",
        help="build a new mission of what a vehicle holds and write it to OUT",
        description="Download by the MAVLink mission protocol; OUT's extension picks the "
        "format. " + _EXIT,
    )
    p.add_argument("--link", required=True, metavar="ENDPOINT", help=_ENDPOINT_HELP)
    p.add_argument("out", metavar="OUT", help="mission file to write (.mission.json, .plan, ...)")
    _common(p)
    p.set_defaults(func=run_download)


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--convention",
        choices=("ardupilot", "px4"),
        help="home as item 0 (ardupilot) or not (px4); default: from the vehicle's heartbeat",
    )
    p.add_argument(
        "--wait", type=float, default=10.0, metavar="S", help="wait this long for a heartbeat"
    )


def _open(endpoint: str, wait_s: float) -> tuple[Any, Any]:
    from weed_core.link import MavPort, wait_vehicle

    port = MavPort(endpoint)
    try:
        port.heartbeat()
        return port, wait_vehicle(port, wait_s)
    except BaseException:
        port.close()
        raise


def run_upload(args: argparse.Namespace) -> int:
    """Upload MISSION; print what the vehicle got and what the mission lost on the way."""
    from weed_core.link import LinkError, check_endpoint, upload_to
    from weed_core.mission.formats import load_mission

    try:
        check_endpoint(args.link)
        mission = load_mission(args.mission)
    except MissionError as exc:
        for problem in exc.problems:
            print(problem, file=sys.stderr)
        return 2
    except LinkError as exc:
        print(exc, file=sys.stderr)
        return 2
    try:
        port, vehicle = _open(args.link, args.wait)
        try:
            done = upload_to(
                port, vehicle, mission, convention=args.convention, capacity=args.capacity
            )
        finally:
            port.close()
    except LinkError as exc:
        print(f"upload failed: {exc}", file=sys.stderr)
        return 1
    summary = done.as_dict()
    if args.json:
        print(json.dumps(summary))
        return 0
    for change in done.dropped:
        print(f"{args.mission}: {change}", file=sys.stderr)
    v = summary["vehicle"]
    print(
        f"uploaded to system {v['system']} ({v['autopilot']}, {v['type']}): {summary['items']} "
        f"mission, {summary['fence_items']} fence, {summary['rally_items']} rally item(s)"
    )
    for kind in done.verified:
        print(f"the {kind} list's final ack was lost: read back from the vehicle, equal")
    return 0


def run_download(args: argparse.Namespace) -> int:
    """Download what the vehicle holds into a new mission file."""
    from weed_core.link import LinkError, check_endpoint, download_from
    from weed_core.mission.formats import format_for_filename, write_mission

    target = format_for_filename(args.out)
    if target is None:
        print(f"{args.out}: unknown output format", file=sys.stderr)
        return 2
    try:
        check_endpoint(args.link)
        port, vehicle = _open(args.link, args.wait)
        try:
            got = download_from(port, vehicle, convention=args.convention)
        finally:
            port.close()
    except MissionError as exc:
        for problem in exc.problems:
            print(f"download: {problem}", file=sys.stderr)
        return 1
    except LinkError as exc:
        print(f"download failed: {exc}", file=sys.stderr)
        return 1
    for change in got.notes:
        print(f"vehicle: {change}", file=sys.stderr)
    out = write_mission(got.mission, target.name)
    Path(args.out).write_bytes(out.data)
    for change in out.dropped:
        print(f"{args.out}: {change}", file=sys.stderr)
    n = len(got.mission.primary.waypoints)
    print(f"wrote {args.out} ({target.name}, {n} waypoint(s) from system {vehicle.system})")
    return 0
