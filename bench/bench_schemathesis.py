"""A long schemathesis run against a real ``weed serve``: every check, many examples.

The test suite's run (tests/api/test_schemathesis.py) takes two examples an operation; this
takes ``--examples`` (default 100) with a random seed, and prints how many scenarios ran,
how long it took and every failure found. Usage:
``python bench/bench_schemathesis.py [--examples N] [--seed S]``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "api"))
# tests.rosbag_util and tests.tilepack_util write the seed log and imagery pack.
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from api_server import start_server
from schema_fuzz import FUZZ_ENV, run_schemathesis, still_up


def main() -> int:
    """Run schemathesis; exit 1 if it found anything."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--examples", type=int, default=100, help="examples per operation")
    parser.add_argument("--seed", type=int, default=None, help="seed (default: random)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        server = start_server(Path(tmp) / "data", FUZZ_ENV)
        try:
            start = time.perf_counter()
            result = run_schemathesis(server, Path(tmp), args.examples, args.seed)
            took = time.perf_counter() - start
            up = still_up(server)
        finally:
            server.stop()
    print(f"{result.scenarios} scenarios, {args.examples} examples an operation, {took:.0f} s")
    print(f"failures: {len(result.failures)}, errors: {len(result.errors)}, server up: {up}")
    for line in result.errors + result.failures:
        print("---\n" + line)
    return 0 if up and not result.failures and not result.errors else 1


if __name__ == "__main__":
    sys.exit(main())
