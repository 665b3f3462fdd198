"""Issue 24 item 5: pictures that decode huge are never decoded; the replay uses thumbnails.

The hostile log is the ROS 2 drive of ``tests/rosbag_util.py`` whose six camera pictures are
13,000 x 13,000 PNGs (a few hundred KB each as stored, 169 MP each decoded), generated here.
Before, its import took 0.4 s but each ``replay.viser`` / ``replay.html`` decoded all six:
13-18 s and +940 MB a download, which a viewer could ask for.
"""

from __future__ import annotations

import io
import tracemalloc
import zipfile
from collections.abc import Iterator
from pathlib import Path

import pytest
from api_server import Server, serving
from PIL import Image

from app.replay.pictures import texture
from app.thumbnails import MAX_PICTURE_PIXELS, thumbs_path
from tests import hostile_forge as forge
from tests.replay.test_export import _decode
from tests.rosbag_util import drive_messages, write_mcap_ros2


def _frustums(recording: bytes) -> list[dict[str, object]]:
    messages = _decode(recording)["messages"]
    assert isinstance(messages, list)
    return [m for _, m in messages if m["type"] == "CameraFrustumMessage"]


def test_a_huge_picture_is_refused_from_its_header_without_decoding() -> None:
    png = forge.huge_png(13_000)
    assert len(png) < 1_000_000
    with pytest.warns(Image.DecompressionBombWarning):  # Pillow warns; it would decode it
        assert Image.open(io.BytesIO(png)).size == (13_000, 13_000)
    assert MAX_PICTURE_PIXELS < 13_000 * 13_000
    tracemalloc.start()
    try:
        assert texture(png) is None
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 8 * 1024**2  # decoding would take 169 MB


def test_a_big_jpeg_is_decoded_at_a_reduced_scale_and_kept() -> None:
    buf = io.BytesIO()
    Image.new("RGB", (6000, 4000), (200, 30, 30)).save(buf, format="JPEG")  # a 24 MP camera
    rgb = texture(buf.getvalue())
    assert rgb is not None and rgb.shape[1] == 320


@pytest.fixture(scope="module")
def srv(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    """A server of this module's own."""
    env = {"WEED_LOAD_EXAMPLES": "0"}
    yield from serving(tmp_path_factory.mktemp("hostile-pictures") / "data", env)


def _import(srv: Server, path: Path) -> str:
    with srv.client() as c:
        r = c.post("/api/runs/import", files={"file": (path.name, path.read_bytes())})
    assert r.status_code == 201, r.text
    run_id: str = r.json()["id"]
    return run_id


def test_huge_pictures_are_left_out_of_the_replay_without_being_decoded(
    srv: Server, tmp_path: Path
) -> None:
    path = tmp_path / "huge-pictures.mcap"
    forge.drive_with_huge_pictures(path)
    run_id = _import(srv, path)
    kept = thumbs_path(srv.data_dir / "runs" / f"{run_id}.mcap")
    with zipfile.ZipFile(kept) as z:
        assert z.namelist() == ["index.json"]  # none of the six could be shrunk: none kept
    with srv.client() as c:
        assert len(c.get(f"/api/runs/{run_id}/images").json()["images"]) == 6  # still listed
        r = c.get(f"/api/runs/{run_id}/replay.viser", timeout=60)
    assert r.status_code == 200
    assert _frustums(r.content) == []


def test_a_replay_is_textured_from_the_thumbnails_kept_at_import(
    srv: Server, tmp_path: Path
) -> None:
    path = tmp_path / "drive.mcap"
    write_mcap_ros2(path, drive_messages())
    run_id = _import(srv, path)
    kept = thumbs_path(srv.data_dir / "runs" / f"{run_id}.mcap")
    with zipfile.ZipFile(kept) as z:
        assert len([n for n in z.namelist() if n.endswith(".jpg")]) == 6
        # Mark the stored thumbnails: the replay must show these, not re-decode the log's.
        for name in z.namelist():
            if name.endswith(".jpg"):
                assert Image.open(io.BytesIO(z.read(name))).size == (64, 48)
    marked = {}
    with zipfile.ZipFile(kept) as z:
        for name in z.namelist():
            marked[name] = z.read(name)
    buf = io.BytesIO()
    Image.new("RGB", (64, 48), (0, 255, 0)).save(buf, format="JPEG", quality=95)
    with zipfile.ZipFile(kept, "w") as z:
        for name, body in marked.items():
            z.writestr(name, buf.getvalue() if name.endswith(".jpg") else body)
    with srv.client() as c:
        r = c.get(f"/api/runs/{run_id}/replay.viser", timeout=60)
    assert r.status_code == 200
    frustums = _frustums(r.content)
    assert len(frustums) == 6
    for m in frustums:
        props = m["props"]
        assert isinstance(props, dict)
        green = Image.open(io.BytesIO(props["_image_data"])).convert("RGB").getpixel((32, 24))
        assert green[1] > 200 and green[0] < 60  # the kept thumbnail, not the log's picture
