"""Download a replay as one file that plays without a server.

Two forms, both made with viser's scene serializer (``ViserServer.get_scene_serializer()``):

- ``.viser``: the recorded scene messages (static geometry once, then the robot's poses with
  ``insert_sleep`` between frames), zstd-compressed. Play it with viser's client build:
  serve the build and the file, open ``index.html?playbackPath=<url of the .viser>``
  (``viser-build-client --out-dir DIR`` writes the build; the wheel also carries it as
  ``viser/client/build/index.html``).
- ``.html``: that client build (a single file: scripts, fonts, environment map inlined) with
  the recording inlined as base64, read by the client from ``window.__VISER_EMBED_DATA__``.
  Open it from disk in any WebGL browser; it needs no server and no network.

viser's player has its own timeline bar (play, pause, scrub) for recordings. Long runs are
played faster so a file stays small: at most ``max_length_s`` of playback at ``fps`` frames.
"""

from __future__ import annotations

import base64
import html
import math
from pathlib import Path

import viser

from app.replay.labels import OVERVIEW_VFOV_DEG
from app.replay.model import prepare_run
from app.replay.pictures import Picture
from app.replay.scene import build_robot, build_static, clip_planes, overview_camera
from app.replay.timeline import pose_at
from weed_core.runlog.data import RunData

DEFAULT_FPS = 10.0
DEFAULT_MAX_LENGTH_S = 120.0


def record_replay(
    data: RunData,
    title: str | None = None,
    fps: float = DEFAULT_FPS,
    max_length_s: float = DEFAULT_MAX_LENGTH_S,
    pictures: list[Picture] | None = None,
) -> bytes:
    """Record a run as a ``.viser`` file (bytes): the whole scene, then the robot moving."""
    if fps <= 0 or max_length_s <= 0:
        raise ValueError(f"fps ({fps}) and max_length_s ({max_length_s}) must be positive")
    run = prepare_run("export", data, title, pictures)
    # A private server on an ephemeral loopback port: recording goes through its shared scene,
    # which no browser is looking at.
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        server.scene.set_up_direction("+z")
        pos, look = overview_camera(run, panel=False)  # the file's player has no panel
        server.initial_camera.position = pos
        server.initial_camera.look_at = look
        server.initial_camera.near, server.initial_camera.far = clip_planes(run)
        server.initial_camera.fov = math.radians(OVERVIEW_VFOV_DEG)  # labels are spread for it
        build_static(server.scene, run, panel=False)
        robot = build_robot(server.scene, run)
        serializer = server.get_scene_serializer()
        speed = max(1.0, run.duration_s / max_length_s)
        frames = int(run.duration_s / speed * fps) + 1
        for k in range(frames):
            t = min(k * speed / fps, run.duration_s)
            robot.set_pose(pose_at(run.data, run.t0_s + t))
            serializer.insert_sleep(1.0 / fps)
        return serializer.serialize()
    finally:
        server.stop()


def replay_html(recording: bytes, title: str = "weed replay") -> str:
    """Wrap a ``.viser`` recording into viser's single-file client: one self-contained page."""
    client = Path(viser.__file__).parent / "client" / "build" / "index.html"
    page = client.read_text(encoding="utf-8")
    payload = base64.b64encode(recording).decode("ascii")
    inject = (
        f'<script>window.__VISER_EMBED_DATA__="{payload}";'
        "window.__VISER_EMBED_CONFIG__={darkMode:false};</script>"
    )
    page = page.replace("<title>Viser</title>", f"<title>{html.escape(title)}</title>", 1)
    head_end = page.index("</head>")
    return page[:head_end] + inject + page[head_end:]


def write_replay_file(
    data: RunData, path: Path, title: str | None = None, pictures: list[Picture] | None = None
) -> Path:
    """Write a replay to ``path``: ``.viser`` (recording) or ``.html`` (self-contained page)."""
    suffix = path.suffix.lower()
    if suffix not in (".viser", ".html"):
        raise ValueError(f"{path}: replay files are .viser or .html, not {suffix or 'no suffix'}")
    recording = record_replay(data, title, pictures=pictures)
    if suffix == ".viser":
        path.write_bytes(recording)
    else:
        path.write_text(replay_html(recording, title or "weed replay"), encoding="utf-8")
    return path
