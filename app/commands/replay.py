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
    p.add_argument("log", nargs="?", help="the run log (.mcap); omit with --demo")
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
    if not path.is_file():
        raise SystemExit(f"weed replay: {path}: no such file")
    from app.replay.service import load_run_file

    return path.stem, load_run_file(path)


def run(args: argparse.Namespace) -> int:
    """Serve the replay until interrupted (or export it to a file)."""
    try:
        run_id, data = _load(args)
    except ValueError as exc:
        print(f"weed replay: {args.log}: {exc}", file=sys.stderr)
        return 2
    if args.export:
        from app.replay.export import write_replay_file

        out = write_replay_file(data, Path(args.export), title=run_id)
        print(f"wrote {out}")
        return 0
    from app.replay.server import ReplayServer

    server = ReplayServer(host=args.host, port=args.port)
    server.open(run_id, data)
    if server.port != args.port:
        print(f"port {args.port} is busy; using {server.port}", file=sys.stderr)
    print(server.url_for(run_id), flush=True)
    try:
        while True:
            time.sleep(1.0)
    finally:
        server.stop()
