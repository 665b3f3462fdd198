"""Benchmark the 3D replay at the size of a real run: load time and scrub rate.

Builds a one-hour synthetic run (36,000 state samples at 10 Hz, a few thousand camera frames),
then measures

- load: log -> RunData (MCAP through the replay's ``load_run_file``, which reads only the topics
  the replay shows; the read of all topics is printed too), -> prepared replay geometry, -> a
  connected client's complete scene (geometry sent over a real websocket). Target: under 2 s.
- scrub: N slider jumps to random times through the server-side API (``ClientView.seek``,
  which is what the slider callback calls), each flushed to the websocket. Target: 30/s or more.
  Then the rate at which those pose updates actually reach a websocket client.

Run: ``.venv/bin/python bench/bench_replay.py``.
"""

from __future__ import annotations

import random
import tempfile
import time
from pathlib import Path

from app.replay.demo import demo_recorder
from app.replay.headless import HeadlessClient
from app.replay.server import ReplayServer
from weed_core.runlog.data import RunData, from_memory

DURATION_S = 3600.0
RATE_HZ = 10.0
SCRUBS = 600
TABS = 4
DELIVERY_S = 3.0


def _load(tmp: Path) -> tuple[RunData, float, str]:
    rec = demo_recorder(DURATION_S, RATE_HZ, side_m=40.0, speed_mps=0.8)
    try:
        from weed_core.runlog import McapRecorder, read_run  # type: ignore[attr-defined]
    except ImportError:
        t = time.perf_counter()
        data = from_memory(rec)
        return data, time.perf_counter() - t, "MemoryRecorder -> RunData (no MCAP reader yet)"
    path = tmp / "hour.mcap"
    writer = McapRecorder(path)
    assert rec.header is not None
    writer.begin(rec.header)
    for s in rec.states:
        writer.state(s)
    for f in rec.frames:
        writer.camera(f)
    for e in rec.events:
        writer.event(e)
    writer.end(rec.summary or {})
    close = getattr(writer, "close", None)
    if callable(close):
        close()
    from app.replay.service import load_run_file

    t = time.perf_counter()
    data = load_run_file(path)  # what the replay does: read_run of the topics it shows
    t_read = time.perf_counter() - t
    t = time.perf_counter()
    read_run(path)
    t_all = time.perf_counter() - t
    how = f"load_run_file({path.name}, {path.stat().st_size} B); all topics {t_all:.3f} s"
    return data, t_read, how


def main() -> None:
    """Print the load time and the scrub rate."""
    with tempfile.TemporaryDirectory() as tmp:
        data, t_read, how = _load(Path(tmp))
    print(f"run: {len(data.t_s)} states, {len(data.frame_t_s)} frames, {len(data.events)} events")
    server = ReplayServer(host="127.0.0.1", port=0)
    try:
        t0 = time.perf_counter()
        path = server.open("hour", data)  # prepares the replay geometry
        t_prep = time.perf_counter() - t0
        run = server.runs()["hour"]
        t1 = time.perf_counter()
        client = HeadlessClient(f"ws://127.0.0.1:{server.port}{path}")
        (view,) = server.wait_for_clients(1, timeout_s=30.0)
        server.flush()
        # Done when the browser side holds the heavy arrays (track and frustums), not before.
        needed = run.track.nbytes + run.frustums.nbytes + run.frustums_hit.nbytes
        while client.bytes_received < needed and time.perf_counter() - t1 < 30.0:
            time.sleep(0.002)
        t_scene = time.perf_counter() - t1
        nodes = len(view.static.handles) if view.static else 0
        print(f"  read   {t_read:6.3f} s  ({how})")
        print(f"  prepare {t_prep:6.3f} s  (track {len(run.track)} segments, "
              f"frustums {len(run.frustums)} segments)")  # fmt: skip
        print(f"  scene  {t_scene:6.3f} s  (connect -> {nodes} nodes + robot, arrays received)")
        load = t_read + t_prep + t_scene
        print(f"LOAD one-hour run: {load:.3f} s (target < 2 s)")

        rng = random.Random(1)
        times = [rng.uniform(0.0, run.duration_s) for _ in range(SCRUBS)]
        t2 = time.perf_counter()
        for t in times:
            view.seek(t)
            server.flush()
        dt = time.perf_counter() - t2
        print(f"SCRUB: {SCRUBS / dt:.0f} updates/s over {SCRUBS} random jumps (target >= 30/s)")
        time.sleep(0.5)
        print(f"  client received {client.bytes_received / 1e6:.2f} MB in total")

        # What reaches the browser: scrub at 60 jumps/s for a few seconds and count the robot
        # pose updates the websocket client receives (viser coalesces a node's updates per
        # send window, so this is the redraw rate a browser can get, not the API rate).
        n0 = client.types["SetPositionMessage"]
        t4 = time.perf_counter()
        k = 0
        while time.perf_counter() - t4 < DELIVERY_S:
            view.seek(rng.uniform(0.0, run.duration_s))
            server.flush()
            k += 1
            time.sleep(max(0.0, t4 + k / 60.0 - time.perf_counter()))
        time.sleep(0.3)
        got = client.types["SetPositionMessage"] - n0
        print(
            f"DELIVERED: {got / DELIVERY_S:.0f} robot pose updates/s reached the client "
            f"while scrubbing at {k / DELIVERY_S:.0f} jumps/s (target >= 30/s)"
        )

        # Four more tabs at once on the same run: each builds its own scene (per-client design).
        t3 = time.perf_counter()
        tabs = [HeadlessClient(f"ws://127.0.0.1:{server.port}{path}") for _ in range(TABS)]
        server.wait_for_clients(1 + TABS, timeout_s=60.0)
        while min(c.bytes_received for c in tabs) < needed and time.perf_counter() - t3 < 60:
            time.sleep(0.002)
        print(
            f"TABS: {TABS} more tabs connected with full scenes in {time.perf_counter() - t3:.3f} s"
        )
        for c in [client, *tabs]:
            c.close()
    finally:
        server.stop()


if __name__ == "__main__":
    main()
