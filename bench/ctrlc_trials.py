"""Trials of Ctrl-C on ``weed campaign``: start, wait, SIGINT the process group, time the exit.

Each trial starts ``python -m app.cli campaign MISSION --runs 100000 --workers 2 --json`` in a
new session (as a terminal would run it), sends SIGINT to the whole process group after a random
wait, and classifies what follows:

- ``ok``: exit 130 within ``--limit-s`` (3 s), the JSON summary on stdout, ``interrupted: N of
  100000 runs finished`` on stderr and no traceback;
- ``early``: exit 130 with only ``interrupted`` on stderr (SIGINT before the campaign began);
- ``slow``: ``ok`` but later than the limit;
- ``bad``: another exit status, a traceback on stderr, or output that does not parse;
- ``hung``: still running ``--hang-s`` after the SIGINT. The command then gets SIGABRT, which
  with ``PYTHONFAULTHANDLER=1`` makes it print every thread's stack (kept in ``--keep DIR``).

``--load K`` runs K busy Python processes meanwhile, the way the browser and Dask tests load the
machine before the CLI tests in the full suite. The mission is the small one of the CLI tests.

Usage: ``python bench/ctrlc_trials.py --trials 40 --min-wait 0.3 --max-wait 8 --load 3``;
prints one line per trial, then the counts per outcome and the exit latency (p50, max).
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))


def small_mission(folder: Path) -> Path:
    """Write the CLI tests' mission (a 40 m route past a rock) and return its path."""
    from simkit import box, mission, poly, route

    fence = [(-30, -30), (70, -30), (70, 30), (-30, 30)]
    m = mission(
        [route("p", [(0, 0), (40, 0)])],
        world={
            "obstacles": [box("rock", 20, -2, 22, 1, kind="rock", height_m=1)],
            "targets": [{"id": "t1", **poly("x", [(42, 3)])["points"][0]}],
        },
        geofence={"points": poly("g", fence)["points"]},
    )
    path = folder / "m.json"
    path.write_text(m.model_dump_json())
    return path


def classify(code: int | None, out: str, err: str, latency: float, limit_s: float) -> str:
    """Name a trial's outcome: ok, early, slow, bad or hung."""
    if code is None:
        return "hung"
    if code == 130 and not out and err.strip() == "interrupted":
        return "early"  # stopped while still importing, before the campaign began
    try:
        summary = json.loads(out)
        good = summary["cancelled"] is True and "error" not in summary["outcomes"]
        good = good and f"interrupted: {summary['runs']} of" in err
    except (ValueError, KeyError, TypeError):
        good = False
    if code != 130 or "Traceback" in err or not good:
        return "bad"
    return "ok" if latency < limit_s else "slow"


def trial(
    args: argparse.Namespace, mission: Path, wait_s: float, keep: Path, n: int
) -> tuple[str, float]:
    """Run one trial; return its outcome and the seconds from SIGINT to exit."""
    cmd = [sys.executable, "-m", "app.cli", "campaign", str(mission), "--runs", str(args.runs)]
    env = {**os.environ, "PYTHONFAULTHANDLER": "1", "PYTHONPATH": os.pathsep.join(sys.path)}
    proc = subprocess.Popen(
        [*cmd, "--workers", str(args.workers), "--json"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        env=env,
        cwd=ROOT,
    )
    time.sleep(wait_s)
    if proc.poll() is not None:
        out, err = proc.communicate()
        (keep / f"trial{n}.err").write_text(err)
        return "bad", 0.0
    os.killpg(proc.pid, signal.SIGINT)
    t0 = time.monotonic()
    try:
        out, err = proc.communicate(timeout=args.hang_s)
        code: int | None = proc.returncode
    except subprocess.TimeoutExpired:
        code = None
        os.kill(proc.pid, signal.SIGABRT)  # faulthandler prints every thread's stack
        time.sleep(1.0)
        os.killpg(proc.pid, signal.SIGKILL)
        out, err = proc.communicate()
    latency = time.monotonic() - t0
    outcome = classify(code, out, err, latency, args.limit_s)
    if outcome not in ("ok", "early"):
        (keep / f"trial{n}-{outcome}.err").write_text(err)
    return outcome, latency


def main() -> None:
    """Run the trials and print the outcome counts and exit latencies."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--trials", type=int, default=20)
    p.add_argument("--min-wait", type=float, default=0.3, help="earliest SIGINT, s after start")
    p.add_argument("--max-wait", type=float, default=8.0, help="latest SIGINT, s after start")
    p.add_argument("--load", type=int, default=0, help="busy processes meanwhile")
    p.add_argument("--runs", type=int, default=100000)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--limit-s", type=float, default=3.0, help="exit later than this is slow")
    p.add_argument("--hang-s", type=float, default=15.0, help="no exit after this is a hang")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--keep", help="folder for the stderr of trials that were not ok")
    args = p.parse_args()
    rnd = random.Random(args.seed)
    tmp = Path(tempfile.mkdtemp(prefix="ctrlc-"))
    keep = Path(args.keep) if args.keep else tmp
    keep.mkdir(parents=True, exist_ok=True)
    mission = small_mission(tmp)
    busy = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(args.load)]
    counts: dict[str, int] = {}
    latencies: list[float] = []
    try:
        for n in range(args.trials):
            wait_s = rnd.uniform(args.min_wait, args.max_wait)
            outcome, latency = trial(args, mission, wait_s, keep, n)
            counts[outcome] = counts.get(outcome, 0) + 1
            if outcome != "hung":
                latencies.append(latency)
            print(
                f"trial {n}: SIGINT at {wait_s:5.2f} s -> {outcome} ({latency:.2f} s)", flush=True
            )
    finally:
        for b in busy:
            b.kill()
            b.wait()
    print(f"outcomes of {args.trials} trials (load {args.load}): {counts}")
    if latencies:
        print(
            f"exit after SIGINT: p50 {statistics.median(latencies):.2f} s, "
            f"max {max(latencies):.2f} s; stderr of the others in {keep}"
        )


if __name__ == "__main__":
    main()
