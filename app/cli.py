"""The ``weed`` command line: one sub-command per module in :mod:`app.commands`.

Each command module exposes ``register(subparsers)``, which adds its parser and sets
``func`` to a handler taking the parsed namespace and returning the exit code. Handlers import
heavy dependencies (FastAPI, viser, matplotlib) lazily so that ``weed robot`` stays quick.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from collections.abc import Sequence

import app.commands


def build_parser() -> argparse.ArgumentParser:
    """Build the parser with every registered sub-command."""
    parser = argparse.ArgumentParser(
        prog="weed",
        description="Mission planning, simulation and replay for the weed robot.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    # Every module in app.commands is a sub-command: adding a command is adding a file.
    names = sorted(m.name for m in pkgutil.iter_modules(app.commands.__path__))
    for name in names:
        module = importlib.import_module(f"app.commands.{name}")
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the process exit code."""
    try:
        # Building the parser imports every command (numpy, pydantic: a second or more on a
        # loaded machine): a Ctrl-C then is an interruption too, not a traceback.
        args = build_parser().parse_args(argv)
        code: int = args.func(args)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    return code


if __name__ == "__main__":
    sys.exit(main())
