"""Run the ``weed`` command line as a user would: a child process of this Python."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path


def weed(*args: str | Path, timeout: float = 60) -> subprocess.CompletedProcess[str]:
    """Run ``python -m app.cli ARGS``; its exit code, stdout and stderr (text), never raising."""
    return subprocess.run(
        [sys.executable, "-m", "app.cli", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )
