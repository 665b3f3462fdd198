"""Server memory and throughput of a campaign run through the HTTP API.

Starts ``weed serve`` against a temporary data folder, stores a short mission, starts a campaign
of ``--runs`` runs (default 1000) with one varied key and polls it to the end, sampling the
resident memory (VmRSS, Linux /proc) of the server process and, apart, of its worker processes
every 0.2 s. Target: the server stays under 500 MB for 1000 runs. Also reads the rows, the CSV
and the failures once at the end and times them.

It also counts what the Analysis tab's live redraws cost (one every ``--redraw-s`` seconds while
the campaign runs, as static/js/analysis.js does), both ways in the same campaign: "whole" is
what the tab did before (the campaign, all rows and the failures at each redraw), "incremental"
what it does now (only the rows stored since, ``?after=SEQ``; the campaign comes with the
progress poll it has anyway and the failures are drawn from the rows). Usage:
``python bench/bench_campaign_api.py [--runs N] [--workers K] [--redraw-s 3]``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "api"))
from api_samples import create
from api_server import start_server
from campaign_samples import open_mission


def rss_mb(pid: int) -> float:
    """Resident memory of one process, MB (0 when it is gone)."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return 0.0


def children(pid: int) -> list[int]:
    """Every descendant process of ``pid``."""
    out: list[int] = []
    todo = [pid]
    while todo:
        p = todo.pop()
        for task in Path(f"/proc/{p}/task").glob("*"):
            try:
                kids = [int(k) for k in (task / "children").read_text().split()]
            except OSError:
                continue
            out.extend(kids)
            todo.extend(kids)
    return out


def main() -> None:
    """Run the campaign and print the figures."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--redraw-s", type=float, default=3.0, help="the tab's live redraw period")
    args = ap.parse_args()
    env = {
        "WEED_LOAD_EXAMPLES": "false",
        "WEED_WORKERS": "1",
        "WEED_CAMPAIGN_WORKERS": str(args.workers),
    }
    with tempfile.TemporaryDirectory() as tmp:
        srv = start_server(Path(tmp) / "data", env)
        pid = srv.proc.pid
        try:
            with srv.client() as c:
                base_mb = rss_mb(pid)
                mid = create(c, open_mission("bench campaign", length_m=10))
                body = {"runs": args.runs, "seed": 0, "vary": ["robot.gps.sigma_m=0.2:2"]}
                t0 = time.perf_counter()
                ident = c.post(f"/api/missions/{mid}/campaigns", json=body).json()["id"]
                peak_server = peak_workers = 0.0
                polls: list[float] = []
                whole = {"requests": 0, "bytes": 0}
                incremental = {"requests": 0, "bytes": 0}
                seq, next_redraw, merged = 0, time.perf_counter(), 0
                while True:
                    t = time.perf_counter()
                    camp = c.get(f"/api/campaigns/{ident}").json()
                    polls.append(time.perf_counter() - t)
                    peak_server = max(peak_server, rss_mb(pid))
                    peak_workers = max(peak_workers, sum(rss_mb(k) for k in children(pid)))
                    if camp["status"] not in ("queued", "running"):
                        break
                    if camp["summary"] and time.perf_counter() >= next_redraw:
                        next_redraw = time.perf_counter() + args.redraw_s
                        for path in ("", "/runs", "/failures"):
                            whole["requests"] += 1
                            whole["bytes"] += len(c.get(f"/api/campaigns/{ident}{path}").content)
                        r = c.get(f"/api/campaigns/{ident}/runs", params={"after": seq})
                        incremental["requests"] += 1
                        incremental["bytes"] += len(r.content)
                        new = r.json()
                        merged += len(new)
                        seq = max([seq, *(row["seq"] for row in new)])
                    time.sleep(0.2)
                wall = time.perf_counter() - t0
                reads = {}
                for name, path in (
                    ("runs json", f"/api/campaigns/{ident}/runs"),
                    ("runs csv", f"/api/campaigns/{ident}/runs?format=csv"),
                    ("failures", f"/api/campaigns/{ident}/failures"),
                    ("campaign", f"/api/campaigns/{ident}"),
                ):
                    t = time.perf_counter()
                    size = len(c.get(path).content)
                    reads[name] = (time.perf_counter() - t, size)
                peak_server = max(peak_server, rss_mb(pid))
        finally:
            srv.stop()
    polls.sort()
    done = camp["progress"]["done"]
    print(f"campaign: {done} runs, status {camp['status']}, engine {camp['engine']}")
    print(f"wall time: {wall:.1f} s, {done / wall:.2f} runs/s on {args.workers} workers")
    print(f"server RSS: start {base_mb:.0f} MB, peak {peak_server:.0f} MB (target < 500 MB)")
    print(f"worker processes RSS (sum, peak): {peak_workers:.0f} MB")
    p50, worst = polls[len(polls) // 2] * 1000, polls[-1] * 1000
    print(f"GET /api/campaigns/{{id}} while running: p50 {p50:.1f} ms, max {worst:.1f} ms")
    for name, cost in (("whole", whole), ("incremental", incremental)):
        print(
            f"live redraws every {args.redraw_s:g} s, {name}: {cost['requests']} requests,"
            f" {cost['bytes'] / 1024:.0f} KiB"
        )
    print(f"(incremental redraws merged {merged} rows; {done} runs in all)")
    for name, (dt, size) in reads.items():
        print(f"read {name}: {dt * 1000:.0f} ms, {size / 1024:.0f} KiB")


if __name__ == "__main__":
    main()
