"""Benchmark the replay's camera pictures: load cost and scene size of textured frustums.

Imports a one-minute ROS 2 drive carrying 300 camera pictures of 1280 x 960 (JPEG, by Pillow),
then measures

- load: the log's pictures -> :func:`app.replay.pictures.load_pictures` (read, decode, shrink
  to 320 px wide, at most ``MAX_TEXTURED`` kept), the time the replay adds to opening a run;
- size: the ``.viser`` recording with and without the pictures (what a downloaded replay and,
  roughly, a tab's scene grow by);
- delivery: a websocket client's complete scene, pictures included.

Run: ``.venv/bin/python bench/bench_replay_pictures.py``.
"""

from __future__ import annotations

import io
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image

from app.replay.export import record_replay
from app.replay.headless import HeadlessClient
from app.replay.pictures import MAX_TEXTURED, load_pictures
from app.replay.server import ReplayServer
from tests.rosbag_util import T0_NS, drive_messages, write_mcap_ros2
from weed_core.runlog import read_run
from weed_core.runlog.foreign import convert_log

PICTURES = 300
SIZE = (1280, 960)


def _jpeg(k: int) -> bytes:
    rng = np.random.default_rng(k)
    small = rng.integers(0, 255, (60, 80, 3), dtype=np.uint8)  # blotches, like foliage
    buf = io.BytesIO()
    Image.fromarray(small).resize(SIZE, Image.Resampling.BICUBIC).save(buf, "JPEG", quality=85)
    return buf.getvalue()


def _messages(every: int) -> Iterator[tuple[str, str, int, dict[str, Any]]]:
    k = 0
    for topic, typ, t_ns, msg in drive_messages(images=False):
        yield topic, typ, t_ns, msg
        i = round((t_ns - T0_NS) / 1e8)
        if topic == "/imu/data" and i % every == 0 and k < PICTURES:
            stamp = {"sec": t_ns // 10**9, "nanosec": t_ns % 10**9}
            img = {"header": {"stamp": stamp, "frame_id": "cam"}, "format": "jpeg"}
            img["data"] = _jpeg(k)
            k += 1
            yield "/camera/image/compressed", "sensor_msgs/msg/CompressedImage", t_ns, img


def main() -> None:
    """Print the figures."""
    with tempfile.TemporaryDirectory() as tmp:
        src, dest = Path(tmp) / "drive.mcap", Path(tmp) / "run.mcap"
        write_mcap_ros2(src, _messages(every=2))
        notes = convert_log(src, dest)
        data = read_run(dest)
        print(f"log: {notes.counts['images_kept']} pictures of {SIZE[0]}x{SIZE[1]}, ", end="")
        print(f"{dest.stat().st_size / 1e6:.1f} MB")
        times = []
        for _ in range(3):
            t = time.perf_counter()
            pictures = load_pictures(dest, data)
            times.append(time.perf_counter() - t)
        print(f"load_pictures: {len(pictures)} textured (cap {MAX_TEXTURED}), ", end="")
        print(f"{min(times):.2f} s best of 3 ({max(times):.2f} s worst)")
        plain = record_replay(data, "bench", fps=2.0)
        textured = record_replay(data, "bench", fps=2.0, pictures=pictures)
        print(f".viser: {len(plain) / 1e6:.2f} MB without pictures, ", end="")
        print(f"{len(textured) / 1e6:.2f} MB with them")
        server = ReplayServer(port=0)
        try:
            route = server.open("bench", data, pictures=pictures)
            t = time.perf_counter()
            client = HeadlessClient(f"ws://127.0.0.1:{server.port}{route}")
            last = f"/run/pictures/{len(pictures) - 1}"
            while not client.saw(last) and time.perf_counter() - t < 30:
                time.sleep(0.005)
            print(
                f"scene with pictures reached a websocket client in {time.perf_counter() - t:.2f} s"
            )
            client.close()
        finally:
            server.stop()


if __name__ == "__main__":
    main()
