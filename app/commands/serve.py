"""``weed serve``: run the web app (API, browser UI) with uvicorn."""

from __future__ import annotations

import argparse
import logging
import os
import sys
from pathlib import Path
from typing import Any


def register(sub: Any) -> None:
    """Add the ``serve`` sub-command."""
    p: argparse.ArgumentParser = sub.add_parser("serve", help="run the web app")
    p.add_argument("--host", help="interface to bind (default 127.0.0.1, or WEED_HOST)")
    p.add_argument("--port", type=int, help="port (default 8000, or WEED_PORT)")
    p.add_argument("--data", type=Path, help="data folder (default ./data, or WEED_DATA_DIR)")
    p.add_argument("--workers", type=int, help="simulation worker processes (WEED_WORKERS)")
    p.add_argument(
        "--tiles",
        action="append",
        type=Path,
        metavar="FILE",
        help="offline imagery pack, MBTiles or PMTiles (repeatable; or WEED_TILES)",
    )
    p.add_argument("--log-level", default="info", help="uvicorn log level (default info)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Start the server; returns when it stops."""
    import uvicorn

    from app.accesslog import log_config
    from app.main import create_app
    from app.settings import Settings
    from app.slowclients import guarded_protocol

    overrides: dict[str, Any] = {}
    if args.host:
        overrides["host"] = args.host
    if args.port is not None:
        overrides["port"] = args.port
    if args.data is not None:
        overrides["data_dir"] = args.data
    if args.workers is not None:
        overrides["workers"] = args.workers
    if args.tiles:
        # Given packs join those of WEED_TILES rather than replace them.
        given = [str(p) for p in args.tiles]
        overrides["tiles"] = ",".join([Settings().tiles, *given]).strip(",")
    settings = Settings(**overrides)
    # Everything the service writes (database, run logs, uploads, the token) is the service's
    # own: other local users read none of it (the data folder 0700, files 0600).
    os.umask(0o077)
    # No log format of the service prints the thread or process; finding them out for every
    # record (a getpid system call among them) was a tenth of a cached read's CPU time.
    logging.logThreads = logging.logProcesses = logging.logMultiprocessing = False
    from app.access import AccessConfigError
    from app.tilepacks import TilePackError

    try:
        app = create_app(settings)
    except AccessConfigError as exc:
        print(f"weed serve: {exc}", file=sys.stderr)
        return 2
    except TilePackError as exc:
        print(f"weed serve: imagery pack refused: {exc}", file=sys.stderr)
        return 2
    print(f"weed: serving http://{settings.host}:{settings.port}/ (data in {settings.data_dir})")
    _say_access(app.state.access)
    _say_hosts(app.state.access, settings.host)
    trusted = [p.strip() for p in settings.trusted_proxies.split(",") if p.strip()]
    # Open progress streams would otherwise hold a stop until their runs end.
    uvicorn.run(
        app,
        host=settings.host,
        port=settings.port,
        log_level=args.log_level,
        # fast_reads off: uvicorn's own access log too (bench/bench_api.py --plain compares)
        log_config=log_config() if settings.fast_reads else uvicorn.config.LOGGING_CONFIG,
        timeout_graceful_shutdown=3,
        # Slow or idle clients lose their connection (app.slowclients); the service keeps its.
        http=guarded_protocol(
            settings.header_timeout_s, settings.body_timeout_s, settings.max_connections_per_client
        ),
        timeout_keep_alive=int(max(1, settings.keep_alive_timeout_s)),
        # uvicorn believes X-Forwarded-For from loopback by default, so any local client (or
        # a proxy that passes the header through) chose the address sign-in throttling keys on.
        proxy_headers=bool(trusted),
        forwarded_allow_ips=trusted or "",
    )
    return 0


def _say_access(access: Any) -> None:
    """Tell the operator how to sign in; a generated token is shown this once only."""
    if not access.enabled:
        print("weed: loopback only, no sign-in (set WEED_AUTH_TOKEN to require one)")
        return
    if access.generated:
        print(
            f"weed: sign-in required. Generated access token (shown only now, kept in "
            f"{access.token_file} with mode 0600):\n    {access.planner_token}",
            flush=True,
        )
    elif access.token_file is not None:
        print(f"weed: sign-in required; the access token is in {access.token_file}")
    else:
        print("weed: sign-in required (WEED_AUTH_TOKEN)")


def _say_hosts(access: Any, bind: str) -> None:
    """On a wildcard bind, list the Host names the service answers (others get 421)."""
    if bind.strip().strip("[]") not in ("0.0.0.0", "::", ""):
        return
    names = ", ".join(sorted(access.allowed_hosts))
    print(f"weed: answering requests for {names} (add others with WEED_ALLOWED_HOSTS)")
