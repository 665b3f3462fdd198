"""The wait for a run through the web app: POST to summary, then the views the browser reads.

Starts ``weed serve`` on a free port against a temporary data folder (as bench/bench_api.py
does), stores ``missions/mod-finale.mission.json`` and then, ``--runs`` times:

1. ``POST /api/missions/{id}/runs``, follows ``GET /api/runs/{id}/stream`` (server-sent events,
   as the browser does) to its ``end`` event and reads ``GET /api/runs/{id}``: "summary" is the
   time from the POST until that answer carries the summary;
2. then, one after the other, the reads the browser makes when it opens the run:
   ``trajectory``, ``series`` (``max_points=2000``), ``track`` and ``comparison``, each timed
   from request to the last byte of its body.

Prints p50/p90/max in milliseconds of each, the load average before and after, and the
simulation's own wall time (the summary's ``wall_time_s``, when it has one); the first run
after the start is timed apart (it may meet a worker that has not imported the simulator).
``--tree PATH`` serves another checkout (e.g. ``git worktree add --detach /tmp/runwait-main
main``) so before and after can be measured side by side in the same minutes on a shared
machine; ``--pause S`` waits between runs so each one meets an idle server, as a person
clicking "Run" does.

Usage: ``python bench/bench_run_wait.py [--runs N] [--tree PATH] [--pause S] [--json]``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import httpx

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests" / "api"))
from api_server import start_server  # noqa: E402

READS = {
    "trajectory": "/api/runs/{id}/trajectory",
    "series": "/api/runs/{id}/series?max_points=2000",
    "track": "/api/runs/{id}/track",
    "comparison": "/api/runs/{id}/comparison",
}


def wait_end(c: httpx.Client, run_id: str) -> None:
    """Follow the run's event stream until its ``end`` event."""
    with c.stream("GET", f"/api/runs/{run_id}/stream") as r:
        assert r.status_code == 200, r.status_code
        for line in r.iter_lines():
            if line.startswith("event: end"):
                return
    raise RuntimeError(f"the stream of run {run_id} closed without an end event")


def one_run(c: httpx.Client, mission_id: str, seed: int) -> dict[str, float]:
    """One run from POST to summary, then each read; seconds per phase."""
    out: dict[str, float] = {}
    t0 = time.perf_counter()
    r = c.post(f"/api/missions/{mission_id}/runs", json={"seed": seed})
    assert r.status_code == 202, r.text
    run_id = r.json()["id"]
    out["post"] = time.perf_counter() - t0
    wait_end(c, run_id)
    out["stream end"] = time.perf_counter() - t0
    run = c.get(f"/api/runs/{run_id}").json()
    out["summary"] = time.perf_counter() - t0
    if run["status"] != "completed" or not run.get("summary"):
        raise RuntimeError(f"run {run_id} ended {run['status']}: {run.get('error')}")
    if isinstance(run["summary"].get("wall_time_s"), int | float):
        out["sim wall (worker)"] = float(run["summary"]["wall_time_s"])
    for name, path in READS.items():
        t = time.perf_counter()
        answer = c.get(path.format(id=run_id))
        out[name] = time.perf_counter() - t
        assert answer.status_code == 200, f"{name}: {answer.status_code} {answer.text[:200]}"
        out[f"{name} KB"] = len(answer.content) / 1000.0
    return out


def table(samples: list[dict[str, float]]) -> dict[str, dict[str, float]]:
    """p50/p90/max of each phase (milliseconds; kilobytes for the sizes)."""
    rows: dict[str, dict[str, float]] = {}
    for key in samples[0]:
        values = sorted(s[key] for s in samples if key in s)
        scale = 1.0 if key.endswith("KB") else 1000.0
        q = statistics.quantiles(values, n=10, method="inclusive") if len(values) > 1 else values
        rows[key] = {
            "p50": statistics.median(values) * scale,
            "p90": q[-1] * scale if len(values) > 1 else values[0] * scale,
            "max": values[-1] * scale,
        }
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10, help="runs to time (after one warm-up)")
    parser.add_argument("--tree", type=Path, default=REPO, help="the checkout to serve")
    parser.add_argument("--pause", type=float, default=0.5, help="seconds idle between runs")
    parser.add_argument("--json", action="store_true", help="print the table as JSON")
    args = parser.parse_args()
    tree = args.tree.resolve()
    env = {"PYTHONPATH": str(tree), "WEED_LOAD_EXAMPLES": "0"}
    finale = json.loads((REPO / "missions" / "mod-finale.mission.json").read_text())
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory(prefix="weed-bench-run-wait-") as tmp:
        server = start_server(Path(tmp) / "data", env=env)
        try:
            with httpx.Client(base_url=server.url, timeout=120.0) as c:
                r = c.post("/api/missions", json=finale)
                assert r.status_code in (200, 201), r.text
                mission_id = r.json()["id"]
                # The first run after the start is reported apart: it may meet a cold worker.
                first = one_run(c, mission_id, 0)
                samples = []
                for i in range(args.runs):
                    time.sleep(args.pause)
                    samples.append(one_run(c, mission_id, i + 1))
        finally:
            server.stop()
    rows = table(samples)
    for key in ("summary", "trajectory"):
        rows[f"first run {key}"] = {q: first[key] * 1000.0 for q in ("p50", "p90", "max")}
    load_after = os.getloadavg()
    if args.json:
        print(json.dumps({"tree": str(tree), "load": [load_before, load_after], "rows": rows}))
        return
    print(
        f"tree {tree}; {args.runs} finale runs; load average {load_before[0]:.1f} -> "
        f"{load_after[0]:.1f}"
    )
    print(f"{'phase':<22}{'p50':>10}{'p90':>10}{'max':>10}")
    for key, row in rows.items():
        unit = "KB" if key.endswith("KB") else "ms"
        print(f"{key:<22}{row['p50']:>10.1f}{row['p90']:>10.1f}{row['max']:>10.1f}  {unit}")


if __name__ == "__main__":
    main()
