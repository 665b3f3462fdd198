"""Hostile inputs against a real server: time to refusal, the server's peak memory, health latency.

Starts ``weed serve`` on a free port, then sends each hostile file of
``tests/api/test_hostile_uploads.py`` (and a few bodies: a JSON mission with 200,000
waypoints, 200,000 tiny multipart fields, four million-coordinate GeoJSON files at once, and
a legitimate 10,000-obstacle mission), one case at a time. For each it prints the answer's
status, the time to it, the server process's peak RSS above what it held before (VmHWM,
reset through ``/proc/PID/clear_refs`` before each case, or sampled every 5 ms where that is
not allowed) and its RSS afterwards. A client polls ``/api/health`` every 20 ms throughout;
its latency percentiles are printed per case and overall.

Since issue 24 it covers every upload path (``bench/hostile_uploads.py``): run logs, ROS bags,
zips of bag folders, pictures (import, then four ``replay.viser`` downloads at once) and tile
packs (upload, then four GETs of a bomb tile), a legitimate log and pack, and a mission save
during eight imports. Imports run in worker processes, so the peak RSS of the server's
children (sampled every 10 ms, above what they held before the case) is printed too.

Targets (issues 12 and 24): every hostile input refused or accepted in < 1 s with < 100 MB
extra memory, memory returned afterwards, ``/api/health`` p99 < 50 ms.
Usage: ``python bench/bench_hostile.py [missions|uploads]`` (default: both).
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import statistics
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import httpx
import psutil

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "api"))
from api_samples import small_mission
from api_server import Server, start_server
from test_hostile_uploads import HOSTILE_FILES, _collection, _coords, _line_feature

sys.path.insert(0, str(Path(__file__).resolve().parent))
import hostile_uploads

MB = 1024 * 1024


def _status(pid: int, key: str) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith(key + ":"):
            return int(line.split()[1]) * 1024
    raise KeyError(key)


class Memory:
    """The server's RSS, and its peak since :meth:`reset`."""

    def __init__(self, pid: int) -> None:
        self.pid = pid
        self._peak = 0
        self._sampling = False
        self._thread: threading.Thread | None = None
        try:
            Path(f"/proc/{pid}/clear_refs").write_text("5")
            self.kernel_peak = True
        except OSError:
            self.kernel_peak = False

    def rss(self) -> int:
        """Resident set size now, bytes."""
        return _status(self.pid, "VmRSS")

    def children(self) -> int:
        """RSS of the server's worker processes (parsers, simulators) together, bytes."""
        total = 0
        for c in psutil.Process(self.pid).children(recursive=True):
            with contextlib.suppress(psutil.Error):  # a worker that ended meanwhile
                total += c.memory_info().rss
        return total

    def reset(self) -> None:
        """Start a new peak from now."""
        if self.kernel_peak:
            Path(f"/proc/{self.pid}/clear_refs").write_text("5")
            return
        self._peak = self.rss()
        self._sampling = True
        self._thread = threading.Thread(target=self._sample, daemon=True)
        self._thread.start()

    def _sample(self) -> None:
        while self._sampling:
            self._peak = max(self._peak, self.rss())
            time.sleep(0.005)

    def peak(self) -> int:
        """The peak RSS since the last reset, bytes."""
        if self.kernel_peak:
            return _status(self.pid, "VmHWM")
        self._sampling = False
        if self._thread is not None:
            self._thread.join()
        return self._peak


class ChildPeak:
    """The peak RSS of the server's children together, sampled every 10 ms in a thread."""

    def __init__(self, memory: Memory) -> None:
        self.memory = memory
        self.peak = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        while not self._stop.is_set():
            self.peak = max(self.peak, self.memory.children())
            time.sleep(0.01)

    def __enter__(self) -> ChildPeak:
        self._thread.start()
        return self

    def __exit__(self, *_: object) -> None:
        self._stop.set()
        self._thread.join()


def _poll(url: str, stop: Any, out: Any) -> None:
    samples = []
    with httpx.Client(base_url=url, timeout=30) as client:
        while not stop.is_set():
            start = time.time()
            client.get("/api/health").raise_for_status()
            samples.append((start, time.time() - start))
            time.sleep(0.02)
    out.put(samples)


class HealthPoller:
    """Poll /api/health every 20 ms from a process of its own (this one's GIL is busy)."""

    def __init__(self, url: str) -> None:
        ctx = mp.get_context("spawn")
        self._stop = ctx.Event()
        self._out: Any = ctx.Queue()
        self._proc = ctx.Process(target=_poll, args=(url, self._stop, self._out), daemon=True)
        self.samples: list[tuple[float, float]] = []

    def __enter__(self) -> HealthPoller:
        self._proc.start()
        return self

    def __exit__(self, *_: object) -> None:
        self._stop.set()
        self.samples = self._out.get(timeout=60)
        self._proc.join()

    def between(self, start: float, end: float) -> list[float]:
        """Latencies of the polls sent from ``start`` to ``end`` (wall clock)."""
        return [took for sent, took in self.samples if start <= sent <= end]


def percentiles(samples_s: list[float]) -> str:
    """p50 / p99 / max of latencies, in milliseconds."""
    if len(samples_s) < 2:
        return "n/a"
    ms = sorted(s * 1000.0 for s in samples_s)
    q = statistics.quantiles(ms, n=100, method="inclusive")
    return f"p50 {q[49]:5.1f}  p99 {q[98]:6.1f}  max {ms[-1]:6.1f}"


def _upload(name: str, data: bytes) -> Callable[[httpx.Client], httpx.Response]:
    return lambda c: c.post("/api/missions/import", files={"file": (name, data)})


def _body(data: bytes) -> Callable[[httpx.Client], httpx.Response]:
    headers = {"content-type": "application/json"}
    return lambda c: c.post("/api/missions", content=data, headers=headers)


def _many_fields() -> Callable[[httpx.Client], httpx.Response]:
    body = b"--b\r\nContent-Disposition: form-data; name=a\r\n\r\n1\r\n" * 200_000 + b"--b--\r\n"
    headers = {"content-type": "multipart/form-data; boundary=b"}
    return lambda c: c.post("/api/missions/import", content=body, headers=headers)


def _four_at_once(data: bytes) -> Callable[[httpx.Client], httpx.Response]:
    def send(c: httpx.Client) -> httpx.Response:
        with ThreadPoolExecutor(4) as pool:
            answers = list(pool.map(lambda _: _upload("four.geojson", data)(c), range(4)))
        return answers[-1]

    return send


def _obstacles(n: int) -> bytes:
    mission: dict[str, Any] = small_mission("10k obstacles")
    mission["obstacles"] = [
        {
            "id": f"o{i}",
            "points": [
                {"lat": 51.181 + (i // 100) * 2e-4 + dy, "lon": -2.03 + (i % 100) * 2e-4 + dx}
                for dx, dy in ((0, 0), (1e-4, 0), (1e-4, 1e-4), (0, 1e-4))
            ],
        }
        for i in range(n)
    ]
    return httpx.Request("POST", "/", json=mission).content


def cases() -> list[tuple[str, Callable[[httpx.Client], httpx.Response]]]:
    """Every case: a name and how to send it."""
    found = [(name, _upload(fn, make())) for name, (fn, make, _) in sorted(HOSTILE_FILES.items())]
    pairs = b",".join([b'{"lat":51.18,"lon":-2.03}'] * 200_000)
    body = httpx.Request("POST", "/", json=small_mission()).content
    found.append(
        (
            "json-body-200k-waypoints",
            _body(body.replace(b'"waypoints":[', b'"waypoints":[' + pairs + b",", 1)),
        )
    )
    found.append(("multipart-200k-fields", _many_fields()))
    million = _collection([_line_feature(_coords(1_000_000))])
    found.append(("four-million-coordinate-geojson-at-once", _four_at_once(million)))
    found.append(("legit-10000-obstacles (accepted)", _body(_obstacles(10_000))))
    return found


def main() -> None:
    """Run every case and print the figures."""
    which = sys.argv[1] if len(sys.argv) > 1 else "all"
    with tempfile.TemporaryDirectory() as tmp:
        chosen: list[tuple[str, Callable[[httpx.Client], httpx.Response]]] = []
        if which in ("all", "missions"):
            chosen += cases()
        if which in ("all", "uploads"):
            (Path(tmp) / "files").mkdir()
            chosen += hostile_uploads.cases(Path(tmp) / "files")
        server: Server = start_server(Path(tmp) / "data", {"WEED_LOAD_EXAMPLES": "false"})
        try:
            memory = Memory(server.proc.pid)
            peak_how = "VmHWM" if memory.kernel_peak else "sampled every 5 ms"
            print(f"server pid {server.proc.pid}; peak RSS by {peak_how}")
            start_rss = memory.rss()
            windows = []
            with (
                HealthPoller(server.url) as poller,
                httpx.Client(base_url=server.url, timeout=120) as client,
            ):
                time.sleep(3)  # the poller process starts
                for name, send in chosen:
                    before, kids = memory.rss(), memory.children()
                    memory.reset()
                    t0, w0 = time.perf_counter(), time.time()
                    with ChildPeak(memory) as child:
                        answer = send(client)
                        took = time.perf_counter() - t0
                        time.sleep(0.1)
                    extra = max(0, memory.peak() - before) / MB
                    rss = memory.rss()
                    kid_extra = max(0, child.peak - kids) / MB
                    after = memory.children() / MB
                    w1 = time.time()
                    windows.append(
                        (name, answer.status_code, took, extra, rss, kid_extra, after, w0, w1)
                    )
            print(
                f"{'case':44} status  time s  +peak MB  RSS after  +workers MB  workers after"
                "  health ms"
            )
            for name, status, took, extra, rss, kid_extra, after, w0, w1 in windows:
                print(
                    f"{name[:44]:44} {status:>6} {took:7.2f} {extra:9.1f} {rss / MB:9.0f}M "
                    f"{kid_extra:12.1f} {after:12.0f}M  {percentiles(poller.between(w0, w1))}"
                )
            end_rss = memory.rss()
            all_health = [took for _, took in poller.samples]
            print(f"server RSS: {start_rss / MB:.0f} MB at start, {end_rss / MB:.0f} MB at end")
            print(f"/api/health, all cases: {percentiles(all_health)} ({len(all_health)} polls)")
        finally:
            server.stop()


if __name__ == "__main__":
    main()
