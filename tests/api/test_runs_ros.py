"""ROS logs uploaded to POST /api/runs/import over real HTTP: stored, viewed, replayable."""

from __future__ import annotations

import io
import zipfile
from pathlib import Path
from typing import Any

import httpx
import numpy as np
import pytest
from api_server import Server
from api_wait import start_run, wait_run

from tests.rosbag_util import (
    drive_messages,
    truth,
    truth_latlon,
    write_mcap_ros2,
    write_ros1,
    write_rosbag2,
    zip_folder,
)
from weed_core.geo import LocalFrame
from weed_core.runlog import read_run


def _upload(client: httpx.Client, name: str, data: bytes, **fields: str) -> httpx.Response:
    return client.post("/api/runs/import", files={"file": (name, data)}, data=fields)


def _track_error_m(client: httpx.Client, run_id: str) -> float:
    """Largest distance between the served track (lat/lon) and the true drive."""
    tr = client.get(f"/api/runs/{run_id}/track").json()
    from tests.rosbag_util import ORIGIN

    frame = LocalFrame(*ORIGIN)
    x, y = frame.to_local_array(np.array(tr["lat"], float), np.array(tr["lon"], float))
    want = np.array([truth(t)[:2] for t in tr["t_s"]])
    return float(np.max(np.hypot(x - want[:, 0], y - want[:, 1])))


def _check_imported(client: httpx.Client, r: httpx.Response, container: str) -> dict[str, Any]:
    assert r.status_code == 201, r.text
    run = r.json()
    assert run["status"] == "imported" and run["source"] == container
    assert run["sim_time_s"] == pytest.approx(60.0)
    assert run["import"]["chosen"]["gps"] == ["/gps/fix"]
    assert run["import"]["topics"]["/odom"] == {"type": "nav_msgs/msg/Odometry", "count": 601}
    # track to 1e-8 deg (~1 mm): the served precision
    assert _track_error_m(client, run["id"]) < 0.01
    fc = client.get(f"/api/runs/{run['id']}/trajectory").json()
    track = next(f for f in fc["features"] if f["properties"]["role"] == "track")
    lon, lat = track["geometry"]["coordinates"][-1]
    want_lat, want_lon = truth_latlon(60.0)
    assert abs(lat - want_lat) < 1e-7 and abs(lon - want_lon) < 1e-7
    series = client.get(f"/api/runs/{run['id']}/series").json()
    assert series["points_original"] == 601
    assert series["speed_mps"][100] == pytest.approx(1.0, abs=1e-3)
    return run


def test_ros2_mcap_upload_is_a_run_with_the_true_track(
    server: Server, client: httpx.Client, tmp_path: Path
) -> None:
    write_mcap_ros2(tmp_path / "drive.mcap", drive_messages())
    run = _check_imported(
        client, _upload(client, "drive.mcap", (tmp_path / "drive.mcap").read_bytes()), "ros2-mcap"
    )
    # the stored log is one of ours, readable alone
    stored = read_run(server.data_dir / "runs" / f"{run['id']}.mcap")
    assert len(stored.t_s) == 601 and stored.info.source == "ros2-mcap"


def test_rosbag2_folder_zip_upload(client: httpx.Client, tmp_path: Path) -> None:
    z = zip_folder(write_rosbag2(tmp_path / "bag", drive_messages()), tmp_path / "bag.zip")
    _check_imported(client, _upload(client, "bag.zip", z.read_bytes()), "rosbag2-sqlite")


def test_rosbag2_db3_with_metadata_field(client: httpx.Client, tmp_path: Path) -> None:
    bag = write_rosbag2(tmp_path / "bag", drive_messages())
    db3 = next(bag.glob("*.db3"))
    meta = (bag / "metadata.yaml").read_text()
    r = _upload(client, db3.name, db3.read_bytes(), metadata=meta)
    _check_imported(client, r, "rosbag2-sqlite")
    r = _upload(client, db3.name, db3.read_bytes())
    assert r.status_code == 422 and "metadata.yaml" in r.json()["detail"]["message"]


def test_ros1_bag_upload(client: httpx.Client, tmp_path: Path) -> None:
    write_ros1(tmp_path / "drive.bag", drive_messages())
    _check_imported(
        client, _upload(client, "drive.bag", (tmp_path / "drive.bag").read_bytes()), "ros1-bag"
    )


def test_topics_field_chooses_and_is_checked(client: httpx.Client, tmp_path: Path) -> None:
    write_mcap_ros2(tmp_path / "drive.mcap", drive_messages())
    data = (tmp_path / "drive.mcap").read_bytes()
    r = _upload(client, "drive.mcap", data, topics="gps=/gps/fix pose=/odom")
    assert r.status_code == 201, r.text
    r = _upload(client, "drive.mcap", data, topics="gps=/nothing")
    assert r.status_code == 422
    detail = r.json()["detail"]
    assert "no topic '/nothing' for gps" in detail["message"] and "/gps/fix" in detail["message"]
    r = _upload(client, "drive.mcap", data, topics="speed=/x")
    assert r.status_code == 422 and r.json()["detail"]["problems"][0]["field"] == "topics"


def test_a_bag_without_positions_says_what_it_holds_and_leaks_no_path(
    server: Server, client: httpx.Client, tmp_path: Path
) -> None:
    write_mcap_ros2(tmp_path / "imu.mcap", (m for m in drive_messages() if m[0] == "/imu/data"))
    before = set((server.data_dir / "runs").iterdir())
    r = _upload(client, "imu.mcap", (tmp_path / "imu.mcap").read_bytes())
    assert r.status_code == 422
    text = r.text
    assert "/imu/data (sensor_msgs/msg/Imu, 601)" in text and "NavSatFix" in text
    assert str(server.data_dir) not in text and "/tmp" not in text
    assert set((server.data_dir / "runs").iterdir()) == before


def _zip(entries: dict[str, bytes]) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in entries.items():
            z.writestr(name, data)
    return buf.getvalue()


@pytest.mark.parametrize(
    ("entries", "words"),
    [
        ({"../../evil.txt": b"x"}, "points outside the bag folder"),
        ({"/etc/evil": b"x"}, "points outside the bag folder"),
        ({"notes.txt": b"hello"}, "no rosbag2 metadata.yaml (found: notes.txt)"),
    ],
)
def test_hostile_or_empty_zips_are_refused(
    server: Server, client: httpx.Client, entries: dict[str, bytes], words: str
) -> None:
    r = _upload(client, "bag.zip", _zip(entries))
    assert r.status_code == 422, r.text
    assert words in r.json()["detail"]["message"]
    assert str(server.data_dir) not in r.text
    assert not (server.data_dir.parent / "evil.txt").exists()
    assert not list((server.data_dir / "tmp").glob("weed-bag-*"))


def test_hostile_mcap_uploads_are_refused_with_a_clear_422(
    server: Server, client: httpx.Client, tmp_path: Path
) -> None:
    from tests.mcap_forge import record_claims_more_than_index, zstd_zero_chunk

    record_claims_more_than_index(tmp_path / "liar.mcap")
    zstd_zero_chunk(tmp_path / "bomb.mcap")
    for name, words in (("liar.mcap", "1073741824 bytes"), ("bomb.mcap", "268435456 bytes")):
        r = _upload(client, name, (tmp_path / name).read_bytes())
        assert r.status_code == 422, r.text
        detail = r.json()["detail"]
        assert detail["message"].startswith(f"{name} is not a readable run log")
        assert words in detail["message"] and "over the limit" in detail["message"]
        assert str(server.data_dir) not in r.text
    health = client.get("/api/health")
    assert health.status_code == 200


def test_plan_comparison_of_a_bag_and_of_its_simulation_side_by_side(
    client: httpx.Client, tmp_path: Path
) -> None:
    from tests.rosbag_util import drive_mission

    plan = drive_mission()
    mid = client.post("/api/missions", json=plan).json()["id"]
    write_mcap_ros2(tmp_path / "drive.mcap", drive_messages())
    r = _upload(client, "drive.mcap", (tmp_path / "drive.mcap").read_bytes(), mission_id=mid)
    real = r.json()
    assert r.status_code == 201 and real["mission_id"] == mid
    c = client.get(f"/api/runs/{real['id']}/comparison").json()
    assert c["cross_track_m"]["max"] < 0.01 and c["waypoints_reached"] == 3
    assert [leg["time_s"] for leg in c["legs"]] == [
        pytest.approx(27.0, abs=0.15),
        pytest.approx(30.0, abs=0.15),
    ]
    assert c["stops"]["items"][0]["at_waypoint"] == 2  # numbered from 1, as on the map
    done = wait_run(client, start_run(client, mid, seed=5), timeout_s=60)
    assert done["status"] == "completed", done
    both = client.get(f"/api/runs/{real['id']}/comparison", params={"with": done["id"]}).json()
    assert both["other"]["waypoints_reached"] == 3 and both["other"]["legs"][0]["from"] == "origin"
    assert both["divergence_m"]["p95"] < 3.0
    r = client.get(f"/api/runs/{real['id']}/comparison", params={"route": "nope"})
    assert r.status_code == 422 and "no route 'nope'" in r.text
    r = client.get(f"/api/runs/{real['id']}/comparison", params={"with": "missing"})
    assert r.status_code == 404


def test_comparison_of_a_run_without_a_plan_is_409(client: httpx.Client, tmp_path: Path) -> None:
    write_mcap_ros2(tmp_path / "drive.mcap", drive_messages())
    run = _upload(client, "drive.mcap", (tmp_path / "drive.mcap").read_bytes()).json()
    r = client.get(f"/api/runs/{run['id']}/comparison")
    assert r.status_code == 409 and "no plan" in r.text


def test_camera_images_of_a_bag_are_served_where_they_were_taken(
    client: httpx.Client, tmp_path: Path
) -> None:
    from tests.rosbag_util import image_bytes

    write_mcap_ros2(tmp_path / "drive.mcap", drive_messages())
    run = _upload(client, "drive.mcap", (tmp_path / "drive.mcap").read_bytes()).json()
    assert run["import"]["counts"]["images_kept"] == 6
    images = client.get(f"/api/runs/{run['id']}/images").json()["images"]
    assert [im["t_s"] for im in images] == [5.0, 15.0, 25.0, 35.0, 45.0, 55.0]
    for im in images:
        lat, lon = truth_latlon(im["t_s"])
        assert abs(im["lat"] - lat) < 1e-7 and abs(im["lon"] - lon) < 1e-7
        _x, _y, yaw = truth(im["t_s"])
        assert im["heading_deg"] == pytest.approx((90 - np.degrees(yaw)) % 360, abs=0.01)
        r = client.get(im["url"])
        assert r.status_code == 200 and r.headers["content-type"] == "image/jpeg"
        assert r.content == image_bytes(im["t_s"])
    assert client.get(f"/api/runs/{run['id']}/images/6").status_code == 404
    assert client.get(f"/api/runs/{run['id']}/images/-1").status_code == 422


def test_images_of_a_foxglove_log_are_placed_at_the_pose_of_their_time(
    client: httpx.Client, tmp_path: Path
) -> None:
    import foxglove
    from foxglove.channels import CompressedImageChannel, LocationFixChannel
    from foxglove.messages import CompressedImage, LocationFix

    from tests.rosbag_util import image_bytes

    path = tmp_path / "fox.mcap"
    ctx = foxglove.Context()
    writer = foxglove.open_mcap(str(path), context=ctx)
    fixes, cam = (
        LocationFixChannel("/fix", context=ctx),
        CompressedImageChannel("/cam", context=ctx),
    )
    t0 = 1_765_000_000 * 10**9
    for i in range(41):  # 0.25 s apart, 1.1 m north each
        fixes.log(
            LocationFix(latitude=51.18 + i * 1e-5, longitude=-2.03), log_time=t0 + i * 250_000_000
        )
        if i in (10, 30):
            img = CompressedImage(data=image_bytes(i / 4), format="jpeg", frame_id="cam")
            cam.log(img, log_time=t0 + i * 250_000_000 + 125_000_000)  # between two fixes
    writer.close()
    run = _upload(client, "fox.mcap", path.read_bytes()).json()
    images = client.get(f"/api/runs/{run['id']}/images").json()["images"]
    assert [im["t_s"] for im in images] == [2.625, 7.625]
    assert images[0]["lat"] == pytest.approx(51.18 + 10.5e-5, abs=1e-9)
    assert images[0]["heading_deg"] == pytest.approx(0.0, abs=0.01)  # north, the course
    assert client.get(images[1]["url"]).content == image_bytes(30 / 4)
    assert client.get(f"/api/runs/{run['id']}/images/2").status_code == 404
