"""Count the simulator's instructions per control step with valgrind's callgrind.

Timings on a shared VM swing by 20-50 %; instruction counts do not, so they decide whether a
change to the hot path pays (issue 11). This runs one example mission (seed 1, no recorder)
under ``valgrind --tool=callgrind``, collecting only inside ``Loop.run``, and prints the
instructions of the whole loop and of its stages per control step.

Usage: ``python bench/bench_callgrind.py [--mission mod-qe1-road] [--top 25]``. The compiled
build is what it measures (run with the project's venv after ``make install``); with
``WEED_PURE_PYTHON=1`` it counts the plain-Python build, whose stages are not C functions, so
only the total is printed. Needs ``valgrind`` (Debian: ``apt-get install valgrind``); a QE1 road
run takes about a minute compiled.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
# The compiled loop's C function (mypyc names it CPyDef_<module>___<class>___<method>); the
# plain build has no such function, and the whole process is counted.
COMPILED_RUN = "CPyDef_loop___Loop___run"

CHILD = """
import sys
from weed_core import _native
from weed_core.mission.formats import load_mission
from weed_core.sim import run
mission = load_mission(sys.argv[1])
result = run(mission, seed=1)
print("BUILD", _native.mode())
print("STEPS", result.steps, result.summary["status"], result.summary["reason"])
"""


def main() -> int:
    """Run the mission under callgrind and print instructions per control step."""
    ap = argparse.ArgumentParser()
    ap.add_argument("--mission", default="mod-qe1-road", help="name in missions/")
    ap.add_argument("--top", type=int, default=25, help="stages to list")
    args = ap.parse_args()
    if shutil.which("valgrind") is None:
        print("valgrind is not installed (apt-get install valgrind)", file=sys.stderr)
        return 2
    mission = ROOT / "missions" / f"{args.mission}.mission.json"
    pure = os.environ.get("WEED_PURE_PYTHON", "") not in ("", "0")
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "callgrind.out"
        cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}"]
        if not pure:
            cmd.append(f"--toggle-collect={COMPILED_RUN}")
        cmd += [sys.executable, "-c", CHILD, str(mission)]
        proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, check=False)
        found = re.search(r"BUILD (\S+)", proc.stdout)
        steps_m = re.search(r"STEPS (\d+) (\S+) (\S+)", proc.stdout)
        total_m = re.search(r"Collected : (\d+)", proc.stderr)
        if found is None or steps_m is None or total_m is None:
            print(proc.stdout + proc.stderr, file=sys.stderr)
            return 1
        steps, total = int(steps_m.group(1)), int(total_m.group(1))
        print(f"mission {args.mission} seed 1: {steps} steps, {steps_m.group(2)}")
        print(f"build: {found.group(1)}; counted: {'whole process' if pure else 'Loop.run'}")
        print(f"instructions {total / 1e6:.1f} M, {total / steps / 1e3:.1f}k per control step")
        if not pure:
            print_stages(out, steps, args.top)
    return 0


def print_stages(out: Path, steps: int, top: int) -> None:
    """Print the compiled functions' inclusive instructions per step, largest first."""
    annotate = subprocess.run(
        ["callgrind_annotate", "--inclusive=yes", str(out)],
        capture_output=True,
        text=True,
        check=False,
    ).stdout
    seen: set[str] = set()
    rows: list[tuple[int, str]] = []
    for line in annotate.splitlines():
        m = re.match(r"^\s*([\d,]+) \(\s*[\d.]+%\)\s+(\S+)", line)
        if m is None:
            continue
        name = m.group(2).split(":")[-1]
        if not name.startswith("CPyDef_") or name in seen:
            continue
        seen.add(name)
        rows.append((int(m.group(1).replace(",", "")), name.removeprefix("CPyDef_")))
    print("inclusive instructions per control step (a stage includes what it calls):")
    for count, name in sorted(rows, reverse=True)[:top]:
        print(f"  {count / steps:9.0f}  {name.replace('___', '.')}")


if __name__ == "__main__":
    raise SystemExit(main())
