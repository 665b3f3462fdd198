"""Camera pictures of a log in the 3D replay: each frustum at the picture's pose, textured."""

from __future__ import annotations

import io
import math
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from app.replay.export import record_replay
from app.replay.geometry import camera_wxyz
from app.replay.headless import HeadlessClient
from app.replay.model import prepare_run
from app.replay.pictures import TEXTURE_WIDTH_PX, Picture, load_pictures, spread, texture
from app.replay.server import ReplayServer
from tests.replay.test_export import _decode
from tests.rosbag_util import drive_messages, image_bytes, truth, write_mcap_ros2
from weed_core.runlog import read_run
from weed_core.runlog.data import RunData
from weed_core.runlog.foreign import convert_log


@pytest.fixture(scope="module")
def imported(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, RunData]:
    """A ROS 2 drive with six Pillow JPEGs, imported into our MCAP as the app does."""
    folder = tmp_path_factory.mktemp("pictures")
    write_mcap_ros2(folder / "drive.mcap", drive_messages())
    convert_log(folder / "drive.mcap", folder / "run.mcap")
    return folder / "run.mcap", read_run(folder / "run.mcap")


def _rotate(q: tuple[float, float, float, float], v: tuple[float, float, float]) -> np.ndarray:
    w, x, y, z = q
    r = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
    return r @ np.array(v)


def test_camera_looks_along_body_x_with_its_right_to_body_minus_y() -> None:
    for yaw in (0.0, math.radians(30.0), math.radians(-135.0)):
        q = camera_wxyz(yaw)
        ahead = _rotate(q, (0.0, 0.0, 1.0))  # OpenCV camera +z
        right = _rotate(q, (1.0, 0.0, 0.0))
        down = _rotate(q, (0.0, 1.0, 0.0))
        assert ahead == pytest.approx((math.cos(yaw), math.sin(yaw), 0.0), abs=1e-9)
        assert right == pytest.approx((math.sin(yaw), -math.cos(yaw), 0.0), abs=1e-9)
        assert down == pytest.approx((0.0, 0.0, -1.0), abs=1e-9)


def test_pictures_of_an_imported_log_sit_at_their_poses(imported: tuple[Path, RunData]) -> None:
    path, data = imported
    pictures = load_pictures(path, data)
    assert [p.t_s for p in pictures] == [5.0, 15.0, 25.0, 35.0, 45.0, 55.0]
    for pic in pictures:
        # Where the robot was then, in the run's own local frame (the replay's frame) ...
        x = np.interp(pic.t_s, data.t_s - data.t_s[0], data.x_m)
        y = np.interp(pic.t_s, data.t_s - data.t_s[0], data.y_m)
        assert (pic.x_m, pic.y_m) == pytest.approx((x, y), abs=1e-3)
        # ... and looking the way the logged drive was heading.
        _x, _y, yaw = truth(pic.t_s)
        assert math.remainder(pic.yaw_rad - yaw, math.tau) == pytest.approx(0.0, abs=1e-3)
        # The texture is the logged picture (64 x 48, one colour), decoded.
        assert pic.rgb.shape == (48, 64, 3)
        want = Image.open(io.BytesIO(image_bytes(pic.t_s))).convert("RGB").getpixel((32, 24))
        assert np.abs(pic.rgb[24, 32].astype(int) - np.array(want)).max() <= 3


def test_large_pictures_shrink_and_junk_is_skipped() -> None:
    buf = io.BytesIO()
    Image.new("RGB", (1280, 960), (10, 200, 30)).save(buf, format="PNG")
    rgb = texture(buf.getvalue())
    assert rgb is not None and rgb.shape == (240, TEXTURE_WIDTH_PX, 3)
    assert tuple(rgb[100, 100]) == (10, 200, 30)
    assert texture(b"not a picture") is None
    assert texture(buf.getvalue()[:200]) is None  # truncated


def test_cap_spreads_the_textured_pictures_over_the_run() -> None:
    assert spread(5, 10) == [0, 1, 2, 3, 4]
    picks = spread(1000, 120)
    assert len(picks) == 120 and picks[0] == 0 and picks[-1] == 999
    gaps = np.diff(picks)
    assert gaps.min() >= 8 and gaps.max() <= 9


def _picture_messages(recording: bytes) -> list[dict[str, object]]:
    messages = _decode(recording)["messages"]
    assert isinstance(messages, list)
    return [m for _, m in messages if m["type"] == "CameraFrustumMessage"]


def test_recording_carries_each_frustum_with_its_picture(imported: tuple[Path, RunData]) -> None:
    path, data = imported
    pictures = load_pictures(path, data)
    frustums = _picture_messages(record_replay(data, "drive", fps=2.0, pictures=pictures))
    assert sorted(str(m["name"]) for m in frustums) == [f"/run/pictures/{i}" for i in range(6)]
    for m in frustums:
        props = m["props"]
        assert isinstance(props, dict) and props["_format"] == "jpeg"
        image = Image.open(io.BytesIO(props["_image_data"]))
        assert image.format == "JPEG" and image.size == (64, 48)
        assert props["aspect"] == pytest.approx(64 / 48)
    # Without pictures the recording has no picture frustums (the old behaviour).
    assert _picture_messages(record_replay(data, "drive", fps=2.0)) == []


def test_live_replay_sends_the_textured_frustums_at_the_picture_poses(
    server: ReplayServer, imported: tuple[Path, RunData]
) -> None:
    path, data = imported
    pictures = load_pictures(path, data)
    route = server.open("drive", data, pictures=pictures)
    client = HeadlessClient(f"ws://127.0.0.1:{server.port}{route}")
    try:
        (view,) = server.wait_for_clients(1)
        deadline = time.monotonic() + 10.0
        while not client.saw("/run/pictures/5") and time.monotonic() < deadline:
            time.sleep(0.05)
        assert client.saw("/run/pictures/0") and client.saw("/run/pictures/5")
        assert view.static is not None
        for i, pic in enumerate(pictures):
            handle = view.static.handles[f"picture/{i}"]
            assert handle.position == pytest.approx((pic.x_m, pic.y_m, 0.35))
            assert tuple(handle.wxyz) == pytest.approx(camera_wxyz(pic.yaw_rad))
            assert Image.open(io.BytesIO(handle._image_data)).size == (64, 48)
    finally:
        client.close()


def test_a_log_without_pictures_has_none(tmp_path: Path) -> None:
    write_mcap_ros2(tmp_path / "d.mcap", drive_messages(images=False))
    convert_log(tmp_path / "d.mcap", tmp_path / "r.mcap")
    data = read_run(tmp_path / "r.mcap")
    assert load_pictures(tmp_path / "r.mcap", data) == []
    assert prepare_run("r", data).pictures == []
    one = Picture(0.0, 0.0, 0.0, 0.0, rgb=np.zeros((30, 40, 3), np.uint8))
    assert prepare_run("r", data, pictures=[one]).pictures == [one]


def test_weed_replay_export_of_an_imported_log_keeps_its_pictures(
    imported: tuple[Path, RunData], tmp_path: Path
) -> None:
    from app.cli import main

    path, _data = imported
    out = tmp_path / "drive.viser"
    assert main(["replay", str(path), "--export", str(out)]) == 0
    names = [str(m["name"]) for m in _picture_messages(out.read_bytes())]
    assert sorted(names) == [f"/run/pictures/{i}" for i in range(6)]
