"""Issue 24 items 1, 2 and 6: uploads whose bytes become gigabytes are refused early, over HTTP.

Every hostile file is generated here (``tests/hostile_forge.py``) and sent to a real server.
Before the fixes each of these held the server for tens of seconds to minutes (the client's
30 s timeout ends the test then); the figures are in ``bench/bench_hostile.py``. Here each is
checked to be refused with a message naming the file and the limit, while ``/api/health``
still answers, and with nothing stored.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from api_samples import small_mission
from api_server import Server, serving

from tests import hostile_forge as forge
from tests.rosbag_util import drive_messages, write_mcap_ros2


@pytest.fixture(scope="module")
def imports(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    """A server of this module's own (its import workers are what is tested)."""
    yield from serving(tmp_path_factory.mktemp("imports") / "data", {"WEED_LOAD_EXAMPLES": "false"})


def _refused(server: Server, name: str, data: bytes, expected: str) -> dict[str, object]:
    """Upload ``data`` as a run log; check the 422 names the file and ``expected``."""
    runs = server.data_dir / "runs"
    logs_before = sorted(runs.glob("*.mcap"))
    with server.client() as c:
        r = c.post("/api/runs/import", files={"file": (name, data)})
        assert r.status_code == 422, r.text[:400]
        detail = r.json()["detail"]
        assert name in detail["message"] and expected in detail["message"], detail
        assert "/tmp" not in detail["message"] and "/data" not in detail["message"]
        assert c.get("/api/health", timeout=5).status_code == 200
    assert sorted(runs.glob("*.mcap")) == logs_before  # nothing stored
    assert not list((server.data_dir / "tmp").glob("weed-bag-*"))  # nothing left unpacked
    return detail


def test_a_ros1_bag_with_a_60000_field_definition_is_refused(
    imports: Server, tmp_path: Path
) -> None:
    path = tmp_path / "wide.bag"
    forge.ros1_wide_definition(path)
    assert path.stat().st_size < 4_000_000
    _refused(imports, "wide.bag", path.read_bytes(), "the connection record of topic /wide")


def test_a_ros1_bag_with_a_definition_of_too_many_short_fields_is_refused(
    imports: Server, tmp_path: Path
) -> None:
    path = tmp_path / "fields.bag"
    forge.ros1_wide_definition(path, fields=5000)  # 5000 fields, under the size cap
    detail = _refused(imports, "fields.bag", path.read_bytes(), "is 5000 fields")
    assert "over the limit of 2000 fields" in str(detail["message"])


def test_a_ros2_message_of_8_million_empty_structs_is_refused_before_decoding(
    imports: Server, tmp_path: Path
) -> None:
    path = tmp_path / "empty.mcap"
    forge.ros2_empty_sequence(path)
    assert path.stat().st_size < 4000
    detail = _refused(imports, "empty.mcap", path.read_bytes(), "declares 8000000 items")
    assert "65536 structs" in str(detail["message"])


def test_a_zip_with_a_12_mb_metadata_yaml_is_refused_while_inflating(
    imports: Server, tmp_path: Path
) -> None:
    path = tmp_path / "meta.zip"
    forge.zip_with_huge_metadata(path)
    assert path.stat().st_size < 1_500_000
    _refused(imports, "meta.zip", path.read_bytes(), "over the limit of 1048576 bytes")


@pytest.fixture(scope="module")
def slow_log(tmp_path_factory: pytest.TempPathFactory) -> bytes:
    """A legitimate ROS 2 MCAP of a 10 min drive (about 1 CPU second to import)."""
    path = tmp_path_factory.mktemp("slow") / "drive10.mcap"
    write_mcap_ros2(path, drive_messages(600.0, images=False))
    return path.read_bytes()


@pytest.mark.slow
def test_a_save_does_not_wait_behind_eight_imports(imports: Server, slow_log: bytes) -> None:
    """Eight imports in flight, then a save: the save's answer comes before any import's."""
    with imports.client() as c:
        created = c.post("/api/missions", json=small_mission("saved during imports")).json()
    finished: list[tuple[str, float, int]] = []

    def upload(i: int) -> None:
        with httpx.Client(base_url=imports.url, timeout=120) as c:
            r = c.post("/api/runs/import", files={"file": (f"drive{i}.mcap", slow_log)})
        finished.append(("import", time.monotonic(), r.status_code))

    threads = [threading.Thread(target=upload, args=(i,)) for i in range(8)]
    for t in threads:
        t.start()
    time.sleep(0.5)  # the uploads are in (1 MB each on loopback) and being read
    with imports.client() as c:
        r = c.put(
            f"/api/missions/{created['id']}",
            json=small_mission("saved during imports, v2"),
            headers={"If-Match": f'"{created["id"]}-1"'},
        )
        finished.append(("save", time.monotonic(), r.status_code))
    for t in threads:
        t.join(timeout=180)
    order = [kind for kind, _, _ in sorted(finished, key=lambda f: f[1])]
    assert ("save", 200) in [(k, s) for k, _, s in finished]
    statuses = sorted(s for k, _, s in finished if k == "import")
    # All imported, or told to come back (2 workers, 8 waiting): never a 5xx but the 503.
    assert all(s in (201, 503) for s in statuses), statuses
    assert statuses.count(201) >= 2
    assert order[0] == "save", order
