"""The replay routes of the web app, through real HTTP against ``weed serve`` in a subprocess."""

from __future__ import annotations

import sys
import time
import urllib.parse
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "api"))
from api_samples import small_mission
from api_server import Server, free_port, start_server
from api_wait import start_run, wait_run

from app.replay.headless import HeadlessClient


@pytest.fixture(scope="module")
def served(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Server, int]]:
    replay_port = free_port()
    srv = start_server(
        tmp_path_factory.mktemp("replay-api") / "data",
        env={
            "WEED_REPLAY_PORT": str(replay_port),
            "WEED_LOAD_EXAMPLES": "false",
            # As docker-compose.yml sets it: the UI's link goes through the redirecting route.
            "WEED_REPLAY_URL": "/api/runs/{run_id}/replay",
        },
    )
    yield srv, replay_port
    srv.stop()


def test_replay_paths_are_in_the_openapi_document(served: tuple[Server, int]) -> None:
    with served[0].client() as c:
        paths = c.get("/openapi.json").json()["paths"]
    for p in ("/api/runs/{run_id}/replay", "/api/runs/{run_id}/replay.viser"):
        assert p in paths
    assert "/api/runs/{run_id}/replay.html" in paths


def test_replay_server_starts_with_the_app_on_its_port_at_loopback(
    served: tuple[Server, int],
) -> None:
    _, port = served
    r = httpx.get(f"http://127.0.0.1:{port}/", timeout=10)
    assert r.status_code == 200 and "<html" in r.text.lower()


def test_replay_of_an_unknown_run_is_a_404_naming_it(served: tuple[Server, int]) -> None:
    with served[0].client() as c:
        for suffix in ("replay", "replay.viser", "replay.html"):
            r = c.get(f"/api/runs/no-such-run/{suffix}")
            assert r.status_code == 404
            assert "no-such-run" in r.json()["detail"]["message"]


def test_simulated_run_opens_in_the_replay(served: tuple[Server, int]) -> None:
    srv, port = served
    with srv.client() as c:
        mission = c.post("/api/missions", json=small_mission("replay api")).json()
        run = wait_run(c, start_run(c, mission["id"], seed=3))
        assert run["status"] == "completed", run
        r = c.get(f"/api/runs/{run['id']}/replay")
        assert r.status_code == 200, r.text
        url = r.json()["url"]
        assert url.startswith(f"http://127.0.0.1:{port}/?websocket=ws://127.0.0.1:{port}/run/")
        # The UI builds its link from the config template; a browser following it (asking
        # for HTML) is sent straight to the replay.
        template = c.get("/api/config").json()["replay_url"]
        assert template == "/api/runs/{run_id}/replay"
        nav = c.get(
            template.replace("{run_id}", run["id"]),
            headers={"accept": "text/html,application/xhtml+xml,*/*;q=0.8"},
            follow_redirects=False,
        )
        assert nav.status_code == 307 and nav.headers["location"] == url
        ws = urllib.parse.parse_qs(urllib.parse.urlparse(url).query)["websocket"][0]
        client = HeadlessClient(ws)
        try:
            deadline = time.monotonic() + 20
            wheel = "/run/robot/module_3/wheel_right"
            while not (client.saw("/run/track") and client.saw(wheel)):
                assert time.monotonic() < deadline, "the run's scene did not arrive"
                time.sleep(0.05)
            assert client.saw("/run/routes/0_primary")  # the mission came with the log
        finally:
            client.close()
        # The app's link can carry the slider's time: the replay tab opens there.
        at = c.get(f"/api/runs/{run['id']}/replay", params={"t": 12.5}).json()["url"]
        ws_at = urllib.parse.parse_qs(urllib.parse.urlparse(at).query)["websocket"][0]
        assert ws_at.endswith("?t=12.5")
        bad = c.get(f"/api/runs/{run['id']}/replay", params={"t": -3})
        assert bad.status_code == 422 and "Traceback" not in bad.text
        page = c.get(f"/api/runs/{run['id']}/replay.html")
        assert page.status_code == 200
        assert "__VISER_EMBED_DATA__" in page.text


def test_an_imported_log_replays_with_its_pictures_in_the_frustums(
    served: tuple[Server, int], tmp_path: Path
) -> None:
    import io

    from PIL import Image

    from tests.replay.test_export import _decode
    from tests.rosbag_util import drive_messages, write_mcap_ros2

    write_mcap_ros2(tmp_path / "drive.mcap", drive_messages())
    srv, _port = served
    with srv.client() as c:
        files = {"file": ("drive.mcap", (tmp_path / "drive.mcap").read_bytes())}
        run = c.post("/api/runs/import", files=files).json()
        url = c.get(f"/api/runs/{run['id']}/replay").json()["url"]
        ws = urllib.parse.parse_qs(urllib.parse.urlparse(url).query)["websocket"][0]
        client = HeadlessClient(ws)
        try:
            deadline = time.monotonic() + 20
            while not client.saw("/run/pictures/5"):
                assert time.monotonic() < deadline, "the pictures' frustums did not arrive"
                time.sleep(0.05)
            assert client.types["CameraFrustumMessage"] >= 6
        finally:
            client.close()
        recording = c.get(f"/api/runs/{run['id']}/replay.viser")
        assert recording.status_code == 200
    messages = _decode(recording.content)["messages"]
    assert isinstance(messages, list)
    frustums = [m for _, m in messages if m["type"] == "CameraFrustumMessage"]
    assert len(frustums) == 6
    for m in frustums:
        image = Image.open(io.BytesIO(m["props"]["_image_data"]))
        assert image.size == (64, 48)
