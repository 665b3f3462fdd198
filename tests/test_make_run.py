"""``make run PORT=... DATA=... HOST=...`` serves where it is told, and the README says so."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def test_make_run_takes_port_data_and_host_and_the_readme_says_so() -> None:
    make = shutil.which("make")
    if make is None:
        pytest.fail("make is not installed")
    # -n prints the commands without running them (no install, no server).
    out = subprocess.run(
        [make, "-n", "run", "PORT=8123", "DATA=/tmp/weed-elsewhere", "HOST=0.0.0.0"],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=60,
        check=True,
    ).stdout
    serve = [line for line in out.splitlines() if " serve " in line]
    assert serve, out
    assert "--host 0.0.0.0 --port 8123 --data /tmp/weed-elsewhere" in serve[-1]
    readme = (REPO / "README.md").read_text()
    assert re.search(r"make run PORT=\d+ DATA=\S+", readme), "README: make run PORT=... DATA=..."
