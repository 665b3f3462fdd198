"""API latency on loopback: percentiles at 50 concurrent clients, and /api/health under load.

Starts ``weed serve`` on a free port against a temporary data folder, then

1. GET /api/missions and GET /api/missions/{id} from 50 concurrent clients, each on its own
   keep-alive connection, target p99 < 20 ms. Two loads: an open loop (the 50 clients share
   ``--rate`` requests/s on a fixed schedule, latency counted from the scheduled time) and a
   closed loop (each client sends again as soon as it has its answer: saturation, where the
   latency is 50 / throughput by Little's law and says more about the machine than the app);
   Then the same open loop with ``If-None-Match`` (answered ``304 Not Modified``), as a
   browser that already holds the answer polls;
2. GET /api/health while two simulations run in the worker pool, target p99 < 50 ms: one
   client polling like the browser does, then the same two loads.

Prints p50/p95/p99/max in milliseconds and the request rate. Usage:
``python bench/bench_api.py [--requests N] [--clients C] [--plain]``; ``--plain`` turns off
the memory answers and the batched access log (``WEED_FAST_READS=0``) to measure what they save.
"""

from __future__ import annotations

import argparse
import asyncio
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import httpx

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "api"))
from api_server import Server, start_server


def percentiles(samples_s: list[float]) -> dict[str, float]:
    """p50, p95, p99 and max of latencies, in milliseconds."""
    ms = sorted(s * 1000.0 for s in samples_s)
    q = statistics.quantiles(ms, n=100, method="inclusive")
    return {"p50": q[49], "p95": q[94], "p99": q[98], "max": ms[-1]}


def mission(name: str, n: int, step_deg: float) -> dict[str, Any]:
    """A mission with one route of ``n`` waypoints heading east."""
    return {
        "name": name,
        "origin": {"lat": 51.18, "lon": -2.03},
        "routes": [
            {
                "id": "primary",
                "waypoints": [{"lat": 51.18, "lon": -2.03 + i * step_deg} for i in range(n)],
            }
        ],
        "settings": {"time_budget_s": 7200},
    }


class Connection:
    """One keep-alive HTTP/1.1 connection on asyncio streams.

    The load generator shares two cores with the server; httpx's per-request overhead at 50
    concurrent requests would be measured instead of the server, so requests are written by
    hand (GET only, Content-Length bodies, which is all uvicorn sends for these endpoints).
    """

    def __init__(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        self.reader, self.writer = reader, writer

    @classmethod
    async def open(cls, url: str) -> Connection:
        host, port = url.removeprefix("http://").split(":")
        reader, writer = await asyncio.open_connection(host, int(port))
        return cls(reader, writer)

    async def get(self, path: str, etag: str | None = None) -> tuple[int, bytes]:
        """GET ``path`` (with If-None-Match when ``etag``); the status and the body."""
        extra = f"If-None-Match: {etag}\r\n" if etag else ""
        self.writer.write(f"GET {path} HTTP/1.1\r\nHost: 127.0.0.1\r\n{extra}\r\n".encode())
        head = await self.reader.readuntil(b"\r\n\r\n")
        status = int(head.split(b" ", 2)[1])
        length = 0
        for line in head.split(b"\r\n"):
            if line.lower().startswith(b"content-length:"):
                length = int(line.split(b":", 1)[1])
        body = await self.reader.readexactly(length)
        return status, body

    def close(self) -> None:
        self.writer.close()


async def closed_loop(
    url: str, paths: list[str], clients: int, total: int, tags: dict[str, str] | None = None
) -> tuple[list[float], float]:
    """``clients`` concurrent clients send ``total`` requests; return latencies and wall time."""
    latencies: list[float] = []
    remaining = total
    conns = [await Connection.open(url) for _ in range(clients)]
    # Warm up every connection first so connects are not counted.
    await asyncio.gather(*(c.get(paths[0]) for c in conns))

    async def one(k: int, conn: Connection) -> None:
        nonlocal remaining
        i = k
        while remaining > 0:
            remaining -= 1
            path = paths[i % len(paths)]
            t0 = time.perf_counter()
            status, body = await conn.get(path, tags.get(path) if tags else None)
            latencies.append(time.perf_counter() - t0)
            if status != (304 if tags else 200):
                raise RuntimeError(f"{path}: {status} {body[:200]!r}")
            i += 1

    t0 = time.perf_counter()
    await asyncio.gather(*(one(k, c) for k, c in enumerate(conns)))
    wall = time.perf_counter() - t0
    for c in conns:
        c.close()
    return latencies, wall


async def open_loop(
    url: str,
    paths: list[str],
    clients: int,
    rate_per_client: float,
    duration_s: float,
    tags: dict[str, str] | None = None,
) -> tuple[list[float], float]:
    """``clients`` clients each send ``rate_per_client`` requests/s on a fixed schedule.

    Latency is counted from the scheduled send time, so a stalled server is charged for the
    requests it delayed (no coordinated omission).
    """
    latencies: list[float] = []
    conns = [await Connection.open(url) for _ in range(clients)]
    await asyncio.gather(*(c.get(paths[0]) for c in conns))
    interval = 1.0 / rate_per_client
    start = time.perf_counter() + 0.05

    async def one(k: int, conn: Connection) -> None:
        n = int(duration_s * rate_per_client)
        for i in range(n):
            due = start + (k / clients + i) * interval
            delay = due - time.perf_counter()
            if delay > 0:
                await asyncio.sleep(delay)
            path = paths[(k + i) % len(paths)]
            status, _ = await conn.get(path, tags.get(path) if tags else None)
            latencies.append(time.perf_counter() - due)
            if status != (304 if tags else 200):
                raise RuntimeError(f"status {status}")

    t0 = time.perf_counter()
    await asyncio.gather(*(one(k, c) for k, c in enumerate(conns)))
    wall = time.perf_counter() - t0
    for c in conns:
        c.close()
    return latencies, wall


async def polling(url: str, path: str, duration_s: float, interval_s: float) -> list[float]:
    """One client asking every ``interval_s`` for ``duration_s``."""
    latencies = []
    conn = await Connection.open(url)
    await conn.get(path)
    end = time.perf_counter() + duration_s
    while time.perf_counter() < end:
        t0 = time.perf_counter()
        status, _ = await conn.get(path)
        latencies.append(time.perf_counter() - t0)
        if status != 200:
            raise RuntimeError(f"{path}: {status}")
        await asyncio.sleep(interval_s)
    conn.close()
    return latencies


def cpu_seconds(pid: int) -> float:
    """User + system CPU time a process has used so far (Linux /proc), s."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


class CpuMeter:
    """The server's and this client's CPU time per request over one phase: figures the
    machine's load changes less than the latencies (a shared or busy machine stretches those).
    The client's figure says whether the load generator, sharing the two cores, is what
    limits a closed loop."""

    def __init__(self, pid: int) -> None:
        self.pid = pid
        self.start = cpu_seconds(pid)
        self.client_start = time.process_time()

    def per_request_us(self, n: int) -> float:
        return (cpu_seconds(self.pid) - self.start) / max(n, 1) * 1e6

    def client_per_request_us(self, n: int) -> float:
        return (time.process_time() - self.client_start) / max(n, 1) * 1e6


def report(
    label: str,
    latencies: list[float],
    wall_s: float | None,
    target_ms: float,
    cpu: CpuMeter | None = None,
) -> None:
    """Print one line of figures."""
    p = percentiles(latencies)
    rate = f", {len(latencies) / wall_s:6.0f} req/s" if wall_s else ""
    if cpu is not None:
        n = len(latencies)
        rate += (
            f", CPU/req server {cpu.per_request_us(n):4.0f} us"
            f" client {cpu.client_per_request_us(n):4.0f} us"
        )
    verdict = "OK" if p["p99"] < target_ms else "MISSED"
    print(
        f"{label:48s} n={len(latencies):5d}  p50 {p['p50']:6.2f}  p95 {p['p95']:6.2f}  "
        f"p99 {p['p99']:6.2f}  max {p['max']:7.2f} ms{rate}  (target p99 < {target_ms:.0f} ms: "
        f"{verdict})"
    )


def wait_running(c: httpx.Client, run_ids: list[str], timeout_s: float = 60) -> None:
    """Wait until every run is running (the workers have started simulating)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        statuses = [c.get(f"/api/runs/{r}").json()["status"] for r in run_ids]
        if all(s == "running" for s in statuses):
            return
        if any(s not in ("queued", "running") for s in statuses):
            raise RuntimeError(f"a run ended before the measurement: {statuses}")
        time.sleep(0.1)
    raise RuntimeError("the runs did not start")


def _use_uvloop() -> None:
    """Run the load generator on uvloop too, so it takes less of the CPU the server needs."""
    try:
        import uvloop
    except ImportError:
        return
    asyncio.set_event_loop_policy(uvloop.EventLoopPolicy())


def main() -> int:
    """Run the benchmark and print the figures."""
    _use_uvloop()
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--requests", type=int, default=5000, help="requests per endpoint")
    ap.add_argument("--clients", type=int, default=50)
    ap.add_argument("--rate", type=float, default=500.0, help="open loop: requests/s in all")
    ap.add_argument("--seconds", type=float, default=6.0, help="open loop: duration")
    ap.add_argument("--health-seconds", type=float, default=6.0)
    ap.add_argument(
        "--plain",
        action="store_true",
        help="plain FastAPI routes: no memory answers (app.hotreads), uvicorn's access log",
    )
    args = ap.parse_args()
    env = {"WEED_WORKERS": "2", "WEED_FAST_READS": "0" if args.plain else "1"}

    with tempfile.TemporaryDirectory() as tmp:
        server: Server = start_server(Path(tmp) / "data", env)
        try:
            with server.client() as c:
                ids = []
                for i in range(20):
                    r = c.post("/api/missions", json=mission(f"bench {i}", 50, 0.0002))
                    r.raise_for_status()
                    ids.append(r.json()["id"])
                count = len(c.get("/api/missions").json())
            load = os.getloadavg()[0]
            print(
                f"server {server.url}, {count} missions, {args.clients} concurrent clients, "
                f"{os.cpu_count()} CPUs, load average {load:.1f} before the run, "
                + ("plain FastAPI" if args.plain else "memory answers (app.hotreads)")
            )

            paths = [f"/api/missions/{i}" for i in ids]
            rate, secs = args.rate, args.seconds
            for label, urls in (
                ("GET /api/missions", ["/api/missions"]),
                ("GET /api/missions/{id} (50 wp)", paths),
            ):
                cpu = CpuMeter(server.proc.pid)
                lat, wall = asyncio.run(
                    open_loop(server.url, urls, args.clients, rate / args.clients, secs)
                )
                report(f"{label}, {rate:.0f} req/s open loop", lat, wall, 20, cpu)
                cpu = CpuMeter(server.proc.pid)
                lat, wall = asyncio.run(closed_loop(server.url, urls, args.clients, args.requests))
                report(f"{label}, closed loop", lat, wall, 20, cpu)
                # What a polling browser sends once it holds the answer: If-None-Match, 304.
                with server.client() as c:
                    tags = {u: c.get(u).headers.get("etag", "") for u in urls}
                if all(tags.values()):
                    cpu = CpuMeter(server.proc.pid)
                    lat, wall = asyncio.run(
                        open_loop(server.url, urls, args.clients, rate / args.clients, secs, tags)
                    )
                    report(f"{label}, 304s, {rate:.0f} req/s open loop", lat, wall, 20, cpu)
                else:
                    print(f"{label}: no ETag, no If-None-Match measurement")

            with server.client() as c:
                long = c.post("/api/missions", json=mission("long", 2, 0.05)).json()["id"]
                runs = [
                    c.post(f"/api/missions/{long}/runs", json={"seed": s}).json()["id"]
                    for s in (1, 2)
                ]
                wait_running(c, runs)
                lat = asyncio.run(polling(server.url, "/api/health", args.health_seconds / 2, 0.02))
                report("GET /api/health, 2 runs, 1 polling client", lat, None, 50)
                cpu = CpuMeter(server.proc.pid)
                lat, wall = asyncio.run(
                    open_loop(server.url, ["/api/health"], args.clients, rate / args.clients, secs)
                )
                report(f"GET /api/health, 2 runs, {rate:.0f} req/s open loop", lat, wall, 50, cpu)
                cpu = CpuMeter(server.proc.pid)
                lat, wall = asyncio.run(
                    closed_loop(server.url, ["/api/health"], args.clients, args.requests // 2)
                )
                report("GET /api/health, 2 runs, closed loop", lat, wall, 50, cpu)
                states = [c.get(f"/api/runs/{r}").json() for r in runs]
                print(
                    "runs during the measurement: "
                    + ", ".join(f"{s['status']} at sim {s['sim_time_s']:.0f} s" for s in states)
                )
                for r in runs:
                    c.post(f"/api/runs/{r}/cancel")
            print(f"load average {os.getloadavg()[0]:.1f} after the run")
        finally:
            server.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
