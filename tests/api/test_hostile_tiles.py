"""Issue 24 items 3 and 4: imagery packs that hang or inflate are refused, over HTTP.

Every hostile pack is generated here (``tests/hostile_forge.py``). Before the fixes the
recursive view hung the server's imagery lock forever (every later upload and delete with it),
the PMTiles directory bomb took 49 s to accept and 26 s per tile, and tile bombs served
hundreds of MB per GET; here each is refused with the reason while other uploads go on, and a
stored pack is opened at start from the verdict of its check at upload.
"""

from __future__ import annotations

import json
import os
import threading
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from api_server import Server, serving, start_server
from tilepack_util import make_mbtiles, png_tile

from tests import hostile_forge as forge


@pytest.fixture(scope="module")
def srv(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    """A server of this module's own, with no packs at start."""
    yield from serving(
        tmp_path_factory.mktemp("hostile-tiles") / "data", {"WEED_LOAD_EXAMPLES": "0"}
    )


def _upload(srv: Server, path: Path, timeout: float = 30) -> httpx.Response:
    with httpx.Client(base_url=srv.url, timeout=timeout) as c:
        return c.post("/api/tiles", files={"file": (path.name, path.read_bytes())})


def _refused(srv: Server, path: Path, expected: str) -> None:
    r = _upload(srv, path)
    assert r.status_code == 422, r.text[:300]
    message = r.json()["detail"]["message"]
    assert path.name in message and expected in message, message
    assert not list((srv.data_dir / "tiles").glob(f"{path.stem.lower()}*"))  # nothing kept


def test_a_recursive_view_is_refused_while_other_uploads_and_deletes_go_on(
    srv: Server, tmp_path: Path
) -> None:
    hostile = tmp_path / "endless.mbtiles"
    forge.mbtiles_recursive_view(hostile)
    good = tmp_path / "good.mbtiles"
    make_mbtiles(good, (10, 200, 10), name="good")
    answers: dict[str, httpx.Response] = {}
    t = threading.Thread(target=lambda: answers.update(hostile=_upload(srv, hostile)))
    t.start()
    r = _upload(srv, good)  # not behind the hostile one's lock
    assert r.status_code == 201, r.text
    with srv.client() as c:
        assert c.delete(f"/api/tiles/{r.json()['name']}").status_code == 204
    t.join(timeout=60)
    r = answers["hostile"]
    assert r.status_code == 422, r.text
    assert "views are refused" in r.json()["detail"]["message"]


def test_a_trigger_is_refused(srv: Server, tmp_path: Path) -> None:
    path = tmp_path / "trigger.mbtiles"
    forge.mbtiles_with_trigger(path)
    _refused(srv, path, "must not hold triggers")


def test_deduplicated_mbtiles_of_mbutil_are_still_read(srv: Server, tmp_path: Path) -> None:
    path = tmp_path / "dedup.mbtiles"
    tile = png_tile((1, 2, 3))
    forge.mbtiles_deduplicated(path, tile)
    r = _upload(srv, path)
    assert r.status_code == 201, r.text
    with srv.client() as c:
        got = c.get(f"/tiles/{r.json()['name']}/1/1/0.png")  # TMS row 1 at zoom 1 is XYZ 0
        assert got.status_code == 200 and got.content == tile


def test_a_pmtiles_root_directory_of_millions_of_entries_is_refused(
    srv: Server, tmp_path: Path
) -> None:
    path = tmp_path / "dirbomb.pmtiles"
    forge.pmtiles_directory_bomb(path)
    assert path.stat().st_size < 20_000
    _refused(srv, path, "inflates to more than 8388608 bytes")


def test_a_pmtiles_directory_claiming_more_entries_than_its_bytes_is_refused(
    srv: Server, tmp_path: Path
) -> None:
    path = tmp_path / "liar.pmtiles"
    forge.pmtiles_directory_bomb(path, entries=300_000)  # 1.2 MB inflated: under the byte cap
    _refused(srv, path, "declares 300000 entries; the limit is 262144")


def test_a_pmtiles_metadata_bomb_is_refused(srv: Server, tmp_path: Path) -> None:
    path = tmp_path / "metabomb.pmtiles"
    forge.pmtiles_metadata_bomb(path)
    _refused(srv, path, "its metadata inflates to more than 1048576 bytes")


def test_an_mbtiles_metadata_bomb_is_refused_and_unread_keys_are_left_alone(
    srv: Server, tmp_path: Path
) -> None:
    path = tmp_path / "attribution.mbtiles"
    forge.mbtiles_metadata_bomb(path, 8 * forge.MiB)
    _refused(srv, path, "metadata 'attribution' is 8388608 bytes")
    quiet = tmp_path / "json.mbtiles"
    forge.mbtiles_metadata_bomb(quiet, 8 * forge.MiB, key="json")  # never read
    assert _upload(srv, quiet).status_code == 201


@pytest.mark.parametrize("kind", ["pmtiles", "mbtiles"])
def test_a_tile_bomb_is_refused_per_request_not_served(
    srv: Server, tmp_path: Path, kind: str
) -> None:
    path = tmp_path / f"tilebomb-{kind}.{kind}"
    if kind == "pmtiles":
        forge.pmtiles_tile_bomb(path)
    else:
        forge.mbtiles_tile_bomb(path, 16 * forge.MiB)
    r = _upload(srv, path)
    assert r.status_code == 201, r.text  # a pack is not read tile by tile at upload
    with srv.client() as c:
        got = c.get(f"/tiles/{r.json()['name']}/0/0/0.png")
    assert got.status_code == 422, got.text[:200]
    assert "over the limit" in got.json()["detail"]["message"]
    assert len(got.content) < 10_000


@pytest.mark.slow
def test_a_stored_pack_is_opened_at_start_by_its_verdict(tmp_path: Path) -> None:
    data = tmp_path / "data"
    server = start_server(data, {"WEED_LOAD_EXAMPLES": "0"})
    try:
        pack = tmp_path / "farm.mbtiles"
        make_mbtiles(pack, (10, 20, 30), name="Farm")
        assert _upload(server, pack).status_code == 201
    finally:
        server.stop()
    stored = data / "tiles" / "farm.mbtiles"
    verdict = data / "tiles" / "farm.mbtiles.verdict.json"
    record = json.loads(verdict.read_text())
    assert record["info"]["title"] == "Farm"
    # A verdict of this very file is believed: the pack is not checked (nor re-read) again.
    record["info"]["title"] = "Farm, as checked at upload"
    verdict.write_text(json.dumps(record))
    server = start_server(data, {"WEED_LOAD_EXAMPLES": "0"})
    try:
        with server.client() as c:
            (listed,) = c.get("/api/tiles").json()["packs"]
        assert listed["title"] == "Farm, as checked at upload"
    finally:
        server.stop()
    # A file changed since (another modification time): checked again, its own title back.
    os.utime(stored, ns=(record["mtime_ns"] + 10**9, record["mtime_ns"] + 10**9))
    server = start_server(data, {"WEED_LOAD_EXAMPLES": "0"})
    try:
        with server.client() as c:
            (listed,) = c.get("/api/tiles").json()["packs"]
        assert listed["title"] == "Farm"
    finally:
        server.stop()
