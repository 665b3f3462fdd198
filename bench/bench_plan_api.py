"""A plan made through the HTTP API: time to the 202, to the result, and /api/health meanwhile.

Starts ``weed serve`` against a temporary data folder, stores the finale mission
(``missions/mod-finale.mission.json``, the 2 x 2 km village's question), starts a plan with
``weed plan``'s defaults (optionally ``--evaluate RUNS``), polls it every 0.2 s and, in between,
times ``GET /api/health``; then accepts the pre-selected candidate and times that. Prints the
figures. Usage: ``python bench/bench_plan_api.py [--evaluate RUNS] [--mission FILE]``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests" / "api"))
from api_server import start_server  # noqa: E402 - after the path it lives on


def main() -> None:
    """Run the bench and print its figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mission", default=str(REPO / "missions" / "mod-finale.mission.json"))
    parser.add_argument("--evaluate", type=int, default=0, help="campaign runs per candidate")
    args = parser.parse_args()
    body = json.loads(Path(args.mission).read_text())
    with tempfile.TemporaryDirectory() as tmp:
        server = start_server(Path(tmp) / "data", {"WEED_LOAD_EXAMPLES": "0"})
        try:
            with server.client() as c:
                r = c.post("/api/missions", json=body)
                r.raise_for_status()
                mid, tag = r.json()["id"], r.headers["etag"]
                t0 = time.perf_counter()
                r = c.post(f"/api/missions/{mid}/plans", json={"evaluate": args.evaluate})
                accepted_s = time.perf_counter() - t0
                r.raise_for_status()
                plan_id = r.json()["id"]
                health: list[float] = []
                while True:
                    plan = c.get(f"/api/plans/{plan_id}").json()
                    if plan.get("status") not in ("queued", "running"):
                        break
                    h0 = time.perf_counter()
                    c.get("/api/health").raise_for_status()
                    health.append(1000 * (time.perf_counter() - h0))
                    time.sleep(0.2)
                wall_s = time.perf_counter() - t0
                if plan.get("status") != "completed":
                    raise SystemExit(f"plan ended {plan}")
                a0 = time.perf_counter()
                r = c.post(
                    f"/api/plans/{plan_id}/accept",
                    json={"candidate": plan["chosen"]},
                    headers={"If-Match": tag},
                )
                r.raise_for_status()
                accept_s = time.perf_counter() - a0
        finally:
            server.stop()
    health.sort()
    p99 = health[min(len(health) - 1, int(0.99 * len(health)))] if health else float("nan")
    print(f"mission {Path(args.mission).name}, evaluate {args.evaluate}")
    print(f"POST plans -> 202: {1000 * accepted_s:.0f} ms")
    print(f"to completed over HTTP: {wall_s:.1f} s (plan_time_s {plan['plan_time_s']} s)")
    print(
        f"GET /api/health while planning: {len(health)} calls, median "
        f"{statistics.median(health) if health else float('nan'):.1f} ms, p99 {p99:.1f} ms, "
        f"max {max(health, default=float('nan')):.1f} ms"
    )
    print(f"accept -> new revision: {1000 * accept_s:.0f} ms")
    best = plan["candidates"][plan["chosen"]]
    print(
        f"chosen: {best['label']}, estimate {best['estimate_s']} s of {plan['budget_s']} s, "
        f"coverage {100 * best['coverage']:.1f} %, {best['scan_points']} scans"
    )


if __name__ == "__main__":
    main()
