"""A vehicle link under 50 Hz telemetry: the server's CPU share and the latency to a browser.

Starts ``weed serve`` on loopback, a stand-in vehicle (pymavlink on a UDP socket, loopback
only) that sends HEARTBEAT at 1 Hz and GLOBAL_POSITION_INT and ATTITUDE at ``--hz`` (50), opens
a link to it and reads ``GET /api/links/{id}/events`` as the browser does. Each position
carries its number in the latitude's last digits, so the event that shows it tells how long it
took from the vehicle's send to the browser's read. CPU is the server process's user + system
time over the window (``/proc``), as a share of one core, against the same window with the
server idle. Targets (issue 23): < 5 % of a core, < 200 ms.

Usage: ``python bench/bench_link.py [--seconds 20] [--hz 50]``.
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

os.environ.setdefault("MAVLINK20", "1")
import httpx
from pymavlink.dialects.v20 import common

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "api"))
import contextlib

from api_server import start_server

LAT0, LON0 = 51.18, -2.03


def cpu_s(pid: int) -> float:
    """User + system CPU seconds of process ``pid`` (its own threads, not its children)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


class Vehicle:
    """Sends telemetry at ``hz`` to whoever sent it a datagram; remembers each send time."""

    def __init__(self, hz: float) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.001)
        self.mav = common.MAVLink(None, srcSystem=1, srcComponent=1)
        self.hz = hz
        self.sent: dict[int, float] = {}
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    @property
    def port(self) -> int:
        """The UDP port it listens on."""
        return int(self.sock.getsockname()[1])

    def _run(self) -> None:
        peer = None
        k = 0
        beat = 0.0
        period = 1.0 / self.hz
        due = time.monotonic()
        while not self.stop.is_set():
            with contextlib.suppress(TimeoutError):
                _, peer = self.sock.recvfrom(4096)
            now = time.monotonic()
            if peer is None or now < due:
                continue
            due += period
            if now - beat >= 1.0:
                beat = now
                hb = self.mav.heartbeat_encode(10, 3, 129, 10, 4, 3)
                self.sock.sendto(hb.pack(self.mav), peer)
            k += 1
            ms = int(now * 1000) & 0xFFFFFFFF
            pos = self.mav.global_position_int_encode(
                ms, round(LAT0 * 1e7) + k, round(LON0 * 1e7), 0, 0, 50, 0, 0, 9000
            )
            att = self.mav.attitude_encode(ms, 0.0, 0.0, 1.57, 0.0, 0.0, 0.0)
            self.sent[k] = time.monotonic()
            self.sock.sendto(pos.pack(self.mav), peer)
            self.sock.sendto(att.pack(self.mav), peer)


def main() -> None:
    """Run the bench and print its figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--hz", type=float, default=50.0)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        server = start_server(Path(tmp) / "data", env={"WEED_LOAD_EXAMPLES": "false"})
        try:
            pid = server.proc.pid
            time.sleep(2.0)
            c0, t0 = cpu_s(pid), time.monotonic()
            time.sleep(args.seconds)
            idle = (cpu_s(pid) - c0) / (time.monotonic() - t0)
            vehicle = Vehicle(args.hz)
            with httpx.Client(base_url=server.url, timeout=30) as c:
                r = c.post("/api/links", json={"endpoint": f"udpout:127.0.0.1:{vehicle.port}"})
                r.raise_for_status()
                link = r.json()["id"]
                lat_ms: list[float] = []
                shown = 0
                with c.stream("GET", f"/api/links/{link}/events") as events:
                    start = time.monotonic()
                    c0 = None
                    for line in events.iter_lines():
                        now = time.monotonic()
                        if c0 is None and now - start > 2.0:  # the link has settled
                            c0, t0 = cpu_s(pid), now
                        if c0 is not None and now - t0 > args.seconds:
                            break
                        if not line.startswith("data: "):
                            continue
                        tel = json.loads(line[6:]).get("telemetry")
                        if not tel or tel.get("lat") is None:
                            continue
                        k = round(tel["lat"] * 1e7) - round(LAT0 * 1e7)
                        if k in vehicle.sent and c0 is not None:
                            lat_ms.append((now - vehicle.sent[k]) * 1000)
                            shown += 1
                busy = (cpu_s(pid) - (c0 or 0)) / (time.monotonic() - t0)
                c.delete(f"/api/links/{link}")
            vehicle.stop.set()
        finally:
            server.stop()
    lat_ms.sort()
    q = statistics.quantiles(lat_ms, n=100) if len(lat_ms) > 2 else [math_nan()] * 99
    print(
        f"telemetry {args.hz:g} Hz for {args.seconds:g} s; browser events with a position: {shown}"
    )
    print(f"server CPU: {busy * 100:.1f} % of a core with the link ({idle * 100:.1f} % idle),")
    print(f"  the link's share {max(0.0, busy - idle) * 100:.1f} % (target < 5 %)")
    print(
        f"vehicle send -> browser read: p50 {q[49]:.1f} ms, p95 {q[94]:.1f} ms, "
        f"p99 {q[98]:.1f} ms, max {lat_ms[-1] if lat_ms else float('nan'):.1f} ms (target < 200 ms)"
    )


def math_nan() -> float:
    """Not a number (no samples)."""
    return float("nan")


if __name__ == "__main__":
    main()
