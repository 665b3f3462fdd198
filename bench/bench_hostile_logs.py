"""Measure what hostile logs cost the reader before it refuses them: wall time, CPU, peak memory.

Each case runs in a fresh child process so its peak RSS (``ru_maxrss``) is its own; the extra
memory is the peak minus the child's RSS right before the read. Cases (issue 12 case 2, and the
zip uploads of ROS bags): a chunk record claiming 1 GiB over an index of 64 KiB, an MCAP of
one zstd chunk of 256 MiB of zeros without an index, the same with 60 MiB (under the chunk cap),
a zip bomb (64 MiB of zeros in a few KiB), a zip of 5,000 entries, and (issue 24) a zip with a
12 MB metadata.yaml, a ROS 1 bag with a 60,000-field definition and a ROS 2 MCAP of one
message of 8 million empty structs, and for scale a valid
ROS 2 MCAP of a 60 s and a 10 min drive (about 13,000 messages). Target: each refused in
under 1 s with under 100 MB extra.

Run: ``WEED_PURE_PYTHON=1 PYTHONPATH=. .venv/bin/python bench/bench_hostile_logs.py``.
"""

from __future__ import annotations

import multiprocessing as mp
import resource
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tests import hostile_forge, mcap_forge
from tests.rosbag_util import drive_messages, write_mcap_ros2


def _rss_mib() -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return float("nan")


def _child(path: str, q: mp.Queue) -> None:  # type: ignore[type-arg]
    from weed_core.runlog.foreign import load_log

    before = _rss_mib()
    t, c = time.perf_counter(), time.process_time()
    try:
        load_log(path, shown=Path(path).name, work_dir=Path(path).parent)
        outcome = "read"
    except Exception as exc:  # the point is which error and how fast
        outcome = f"{type(exc).__name__}: {str(exc)[:70]}"
    wall, cpu = time.perf_counter() - t, time.process_time() - c
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    q.put((wall, cpu, peak - before, outcome))


def main() -> None:
    """Forge each file, read it in a child process, print the figures."""
    cases: list[tuple[str, str, Callable[[Path], object]]] = [
        ("record says 1 GiB, index 64 KiB", "liar.mcap", mcap_forge.record_claims_more_than_index),
        ("zstd 256 MiB of zeros, no index", "bomb.mcap", mcap_forge.zstd_zero_chunk),
        (
            "zstd 60 MiB of zeros, no index",
            "zeros60.mcap",
            lambda p: mcap_forge.zstd_zero_chunk(p, 60 * mcap_forge.MiB),
        ),
        ("zip bomb, 64 MiB of zeros", "bomb.zip", mcap_forge.zip_bomb),
        ("zip of 5,000 entries", "many.zip", mcap_forge.zip_many_entries),
        ("zip, 12 MB metadata.yaml", "meta.zip", hostile_forge.zip_with_huge_metadata),
        ("ROS 1 bag, 60,000-field definition", "wide.bag", hostile_forge.ros1_wide_definition),
        ("ROS 2 MCAP, 8 M empty structs", "empty.mcap", hostile_forge.ros2_empty_sequence),
        (
            "valid ROS 2 MCAP, 60 s drive",
            "drive.mcap",
            lambda p: write_mcap_ros2(p, drive_messages()),
        ),
        (
            "valid ROS 2 MCAP, 10 min drive",
            "drive10.mcap",
            lambda p: write_mcap_ros2(p, drive_messages(600.0)),
        ),
    ]
    ctx = mp.get_context("spawn")
    print(f"{'case':34} {'file':>9} {'wall s':>7} {'cpu s':>6} {'+MiB':>6}  outcome")
    with tempfile.TemporaryDirectory() as tmp:
        for label, name, make in cases:
            path = Path(tmp) / name
            make(path)
            q: mp.Queue = ctx.Queue()  # type: ignore[type-arg]
            p = ctx.Process(target=_child, args=(str(path), q))
            p.start()
            wall, cpu, extra, outcome = q.get(timeout=120)
            p.join()
            size = path.stat().st_size
            print(f"{label:34} {size:>9} {wall:7.3f} {cpu:6.3f} {extra:6.1f}  {outcome}")


if __name__ == "__main__":
    main()
