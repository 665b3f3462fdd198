"""``weed replay RUN.mcap [--port P]``: replay a run log in 3D in the browser (127.0.0.1)."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any


def register(sub: Any) -> None:
    """Add the ``replay`` sub-command."""
    p: argparse.ArgumentParser = sub.add_parser(
        "replay", help="replay a run log in 3D (viser, in the browser)"
    )
    p.add_argument(
        "log",
        nargs="?",
        help="the run log: our or a Foxglove MCAP, a ROS 2 MCAP, a rosbag2 folder (split or "
        "zstd file-compressed too), its zip or a .db3 (its metadata.yaml beside it), or a ROS 1 "
        ".bag; omit with --demo",
    )
    p.add_argument(
        "--topics",
        metavar="ROLE=TOPIC",
        help="ROS logs: which topic fills which role, e.g. 'gps=/fix pose=/odom' "
        "(roles gps, pose, tf, imu, range, image; default: found by type)",
    )
    p.add_argument(
        "--typestore",
        metavar="DISTRO",
        help="rosbag2 bags that store no message definitions (recorded before Iron): the ROS 2 "
        "distro to decode them with, e.g. ros2_humble (default: the distro the bag's "
        "metadata names, else the newest LTS)",
    )
    p.add_argument("--port", type=int, default=8081, help="port to serve on (default 8081)")
    p.add_argument("--host", default="127.0.0.1", help="interface to bind (default 127.0.0.1)")
    p.add_argument("--demo", action="store_true", help="replay a synthetic run instead of a log")
    p.add_argument(
        "--export", metavar="FILE", help="write a self-contained .viser or .html replay and exit"
    )
    p.set_defaults(func=run)


def _load(args: argparse.Namespace) -> tuple[str, Any]:
    if args.demo:
        from app.replay.demo import demo_run

        return "demo", demo_run(240.0)
    if not args.log:
        raise SystemExit("weed replay: give a run log (RUN.mcap) or --demo")
    path = Path(args.log)
    if not path.exists():
        raise SystemExit(f"weed replay: {path}: no such file")
    return path.stem, load_any_log(
        path, getattr(args, "topics", None), getattr(args, "typestore", None)
    )


def load_any_log(path: Path, topics: str | None = None, typestore: str | None = None) -> Any:
    """Read a log of any kind ``weed replay`` takes (see the ``log`` argument) into RunData.

    A rosbag2 folder is read as the upload of its zip is (every file its metadata.yaml lists,
    compressed or not), and so is the folder of a ``.db3`` or ``.mcap`` that its metadata.yaml
    lists. Raises ValueError (with the reader's message) for a log that cannot be read.
    """
    from weed_core.runlog import RunLogError
    from weed_core.runlog.foreign import detect, load_log, parse_topic_choice
    from weed_core.runlog.foreign.typestores import parse_choice

    try:
        choice = parse_topic_choice(topics)
        store = parse_choice(typestore)
        if path.suffix in (".db3", ".mcap") and _listed_in_metadata(path):
            path = path.parent  # the whole bag, every file its metadata lists
        kind = detect(path)
        # a .mcap that is no MCAP at all: the MCAP reader's message says what it starts with
        if (
            kind == "mcap" or (kind == "unknown" and path.suffix.lower() == ".mcap")
        ) and not choice:
            from app.replay.service import load_run_file

            return load_run_file(path)
        return load_log(path, topics=choice, typestore=store, shown=path.name)
    except RunLogError as exc:
        raise ValueError(exc.problem) from exc


def _listed_in_metadata(path: Path) -> bool:
    """Tell whether a file is one of the files of the rosbag2 bag whose folder it is in."""
    from weed_core.runlog import RunLogError
    from weed_core.runlog.foreign.rosbag2 import parse_metadata

    meta = path.parent / "metadata.yaml"
    if not meta.is_file():
        return False
    try:
        return path.name in parse_metadata(str(meta), meta.read_text(errors="replace")).files
    except RunLogError:
        return False


def _pictures(args: argparse.Namespace, data: Any) -> list[Any]:
    """Camera pictures of an MCAP log for its frustums (a bag read in place has none stored)."""
    path = Path(args.log) if args.log and not args.demo else None
    if path is None or not path.is_file() or path.suffix.lower() != ".mcap":
        return []
    from app.replay.pictures import load_pictures

    return load_pictures(path, data)


def run(args: argparse.Namespace) -> int:
    """Serve the replay until interrupted (or export it to a file)."""
    try:
        run_id, data = _load(args)
    except ValueError as exc:
        print(f"weed replay: {args.log}: {exc}", file=sys.stderr)
        return 2
    pictures = _pictures(args, data)
    if args.export:
        from app.replay.export import write_replay_file

        out = write_replay_file(data, Path(args.export), title=run_id, pictures=pictures)
        print(f"wrote {out}")
        return 0
    from app.replay.server import ReplayServer

    server = ReplayServer(host=args.host, port=args.port, gate=_gate(args.host))
    server.open(run_id, data, pictures=pictures)
    if server.port != args.port:
        print(f"port {args.port} is busy; using {server.port}", file=sys.stderr)
    print(server.url_for(run_id), flush=True)
    try:
        while True:
            time.sleep(1.0)
    finally:
        server.stop()


def _gate(host: str) -> Any:
    """Direct tabs only, named by this machine's loopback names or the bound address."""
    from app.access import machine_names
    from app.replay.gate import LOOPBACK_NAMES, ReplayGate

    bind = host.strip().strip("[]").lower()
    hosts = machine_names() if bind in ("0.0.0.0", "::", "") else {bind}
    return ReplayGate(hosts=LOOPBACK_NAMES | frozenset(hosts))
