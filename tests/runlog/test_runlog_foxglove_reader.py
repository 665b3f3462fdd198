"""Our logs read by Foxglove's own MCAP reader (@mcap/core's McapIndexedReader under Node): it
finds messages through the message indexes, so this is what a wrong offset or an unsorted merge
would break in Foxglove, where the `mcap` Python library's reader would not notice."""

from __future__ import annotations

import json
import shutil
import subprocess
from collections import Counter
from pathlib import Path
from typing import Any

import pytest
from mcap.reader import make_reader
from runlog_util import write_synthetic

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "tests" / "js" / "mcap_reader.js"


def _foxglove_read(path: Path, start_ns: int, end_ns: int) -> dict[str, Any]:
    node = shutil.which("node")
    if node is None:
        pytest.fail("node is not installed: this test reads logs with @mcap/core under Node")
    proc = subprocess.run(
        [node, str(SCRIPT), str(path), str(start_ns), str(end_ns)],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    out: dict[str, Any] = json.loads(proc.stdout)
    return out


def test_foxglove_reads_every_message_in_time_order_through_the_index(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    write_synthetic(path, duration_s=1000.0)  # two batches, about 60 chunks
    start_ns, end_ns = 400 * 10**9, 430 * 10**9
    with path.open("rb") as f:
        mine = [(c.topic, m.log_time) for _, c, m in make_reader(f).iter_messages()]
    want = Counter(topic for topic, _ in mine)
    want_window = Counter(topic for topic, t in mine if start_ns <= t <= end_ns)

    got = _foxglove_read(path, start_ns, end_ns)
    assert got["chunks"] > 40
    assert got["all"]["counts"] == dict(want)
    assert got["all"]["ordered"] is True
    # every message but the GeoJSON carries a foxglove timestamp, and it is the log time
    assert got["all"]["stamped"] == len(mine) - want["/mission/geojson"]
    assert got["all"]["mismatched"] == 0
    assert got["window"]["counts"] == dict(want_window)
    assert got["window"]["ordered"] is True and got["window"]["mismatched"] == 0
    assert sum(want_window.values()) > 30 * 50
