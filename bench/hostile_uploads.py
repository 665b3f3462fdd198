"""The upload paths of issue 24 as bench cases: logs, bags, pictures, zips and tile packs.

Each case is a name and a function that sends it to a running server; the files are forged
by ``tests/hostile_forge.py`` and ``tests/mcap_forge.py`` (the tests' own hostile files) into
a temporary folder once, before any case is timed. ``bench/bench_hostile.py`` runs them with
the mission-file cases and prints time, memory and ``/api/health`` figures for each.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import httpx

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "tests"))

from tests import hostile_forge as forge  # noqa: E402
from tests import mcap_forge  # noqa: E402
from tests.rosbag_util import drive_messages, write_mcap_ros2  # noqa: E402
from tests.tilepack_util import make_mbtiles  # noqa: E402

Send = Callable[[httpx.Client], httpx.Response]


def _log(path: Path) -> Send:
    data = path.read_bytes()
    return lambda c: c.post("/api/runs/import", files={"file": (path.name, data)}, timeout=900)


def _pack(path: Path) -> Send:
    data = path.read_bytes()
    return lambda c: c.post("/api/tiles", files={"file": (path.name, data)}, timeout=900)


def _then_gets(upload: Send, url_of: Callable[[dict[str, Any]], str], gets: int) -> Send:
    """Upload, then GET ``url_of(created)`` ``gets`` times at once (answers: the last one)."""

    def send(c: httpx.Client) -> httpx.Response:
        r = upload(c)
        if r.status_code != 201:
            return r
        url = url_of(r.json())
        with ThreadPoolExecutor(gets) as pool:
            answers = list(pool.map(lambda _: c.get(url, timeout=900), range(gets)))
        return answers[-1]

    return send


def _pack_then_tiles(path: Path, gets: int = 4) -> Send:
    """Upload a pack, then GET its tile 0/0/0 ``gets`` times at once."""
    return _then_gets(_pack(path), lambda pack: f"/tiles/{pack['name']}/0/0/0.png", gets)


def _import_then_replays(path: Path, downloads: int = 4) -> Send:
    """Import a log, then download its ``replay.viser`` ``downloads`` times at once."""
    return _then_gets(_log(path), lambda run: f"/api/runs/{run['id']}/replay.viser", downloads)


def _save_during_imports(path: Path, imports: int = 8) -> Send:
    """Start ``imports`` imports of a legitimate log, then save a mission; answer: the save.

    Prints how long the save took and how many imports had finished before it.
    """
    from api_samples import small_mission

    data = path.read_bytes()

    def send(c: httpx.Client) -> httpx.Response:
        created = c.post("/api/missions", json=small_mission("bench save")).json()
        done: list[float] = []

        def one(i: int) -> None:
            with httpx.Client(base_url=str(c.base_url), timeout=900) as own:
                own.post("/api/runs/import", files={"file": (f"d{i}.mcap", data)})
            done.append(time.monotonic())

        threads = [threading.Thread(target=one, args=(i,)) for i in range(imports)]
        for t in threads:
            t.start()
        time.sleep(0.5)
        t0 = time.monotonic()
        r = c.put(
            f"/api/missions/{created['id']}",
            json=small_mission("bench save 2"),
            headers={"If-Match": f'"{created["id"]}-1"'},
            timeout=900,
        )
        took = time.monotonic() - t0
        before = sum(1 for d in done if d <= t0 + took)
        for t in threads:
            t.join()
        print(
            f"    save during {imports} imports: {took * 1000:.0f} ms, {before} imports done first"
        )
        return r

    return send


def cases(tmp: Path) -> list[tuple[str, Send]]:
    """Forge every file under ``tmp``; return the cases in the order they run."""
    made: dict[str, Path] = {}

    def make(name: str, fn: Callable[[Path], Any]) -> Path:
        made[name] = tmp / name
        fn(made[name])
        return made[name]

    found: list[tuple[str, Send]] = [
        (
            "log: chunk claims 1 GiB over its index",
            _log(make("liar.mcap", mcap_forge.record_claims_more_than_index)),
        ),
        ("log: zstd 256 MiB of zeros", _log(make("zeros.mcap", mcap_forge.zstd_zero_chunk))),
        ("zip: bomb, 64 MiB of zeros", _log(make("bomb.zip", mcap_forge.zip_bomb))),
        ("zip: 5,000 entries", _log(make("many.zip", mcap_forge.zip_many_entries))),
        (
            "zip: 12 MB metadata.yaml (1 MB zip)",
            _log(make("meta.zip", forge.zip_with_huge_metadata)),
        ),
        ("bag: ROS 1, 60,000-field definition", _log(make("wide.bag", forge.ros1_wide_definition))),
        (
            "bag: ROS 1, 300,000-field definition",
            _log(make("wider.bag", lambda p: forge.ros1_wide_definition(p, 300_000))),
        ),
        ("bag: ROS 2 MCAP, 8 M empty structs", _log(make("empty.mcap", forge.ros2_empty_sequence))),
        (
            "pictures: 6 x 13k^2 PNG + 4 replay.viser",
            _import_then_replays(make("huge-pictures.mcap", forge.drive_with_huge_pictures)),
        ),
        (
            "pictures: legit drive + 4 replay.viser",
            _import_then_replays(
                make("drive.mcap", lambda p: write_mcap_ros2(p, drive_messages()))
            ),
        ),
        (
            "tiles: MBTiles recursive VIEW",
            _pack(make("endless.mbtiles", forge.mbtiles_recursive_view)),
        ),
        ("tiles: MBTiles trigger", _pack(make("trigger.mbtiles", forge.mbtiles_with_trigger))),
        (
            "tiles: MBTiles 64 MB attribution",
            _pack(make("attr.mbtiles", forge.mbtiles_metadata_bomb)),
        ),
        (
            "tiles: MBTiles 64 MB tile + 4 GETs",
            _pack_then_tiles(make("tilebomb.mbtiles", forge.mbtiles_tile_bomb)),
        ),
        (
            "tiles: PMTiles 4 M-entry root (16 KB)",
            _pack(make("dirbomb.pmtiles", forge.pmtiles_directory_bomb)),
        ),
        (
            "tiles: PMTiles 256 MB gzip metadata",
            _pack(make("metabomb.pmtiles", forge.pmtiles_metadata_bomb)),
        ),
        (
            "tiles: PMTiles 400 MB gzip tile + 4 GETs",
            _pack_then_tiles(make("tilebomb.pmtiles", forge.pmtiles_tile_bomb)),
        ),
        (
            "tiles: legit MBTiles (accepted)",
            _pack(make("farm.mbtiles", lambda p: make_mbtiles(p, (10, 120, 10)))),
        ),
    ]
    slow = make("drive10.mcap", lambda p: write_mcap_ros2(p, drive_messages(600.0, images=False)))
    found.append(("log: legit 10 min ROS 2 drive (accepted)", _log(slow)))
    found.append(("save during 8 legit 10 min imports", _save_during_imports(slow)))
    return found
