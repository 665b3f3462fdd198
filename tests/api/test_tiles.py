"""Offline imagery through a real server: packs given with WEED_TILES, uploads, tiles, ranges."""

from __future__ import annotations

import sqlite3
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from api_server import Server, serving, start_server
from pmtiles.tile import TileType
from tilepack_util import make_mbtiles, make_pmtiles


@pytest.fixture(scope="module")
def packs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """An MBTiles and a PMTiles pack of real PNG tiles."""
    root = tmp_path_factory.mktemp("packs")
    return {"farm": root / "Farm Ortho.mbtiles", "survey": root / "survey.pmtiles"}


@pytest.fixture(scope="module")
def tiles(packs: dict[str, Path]) -> dict[str, dict[tuple[int, int, int], bytes]]:
    """The tiles written into each pack, by XYZ key."""
    return {
        "farm-ortho": make_mbtiles(packs["farm"], (30, 120, 30), name="Farm ortho"),
        "survey": make_pmtiles(packs["survey"], (200, 40, 40), name="Survey 2026"),
    }


@pytest.fixture(scope="module")
def srv(
    tmp_path_factory: pytest.TempPathFactory,
    packs: dict[str, Path],
    tiles: dict[str, dict[tuple[int, int, int], bytes]],
) -> Iterator[Server]:
    """A server given both packs in WEED_TILES (comma-separated)."""
    env = {"WEED_TILES": f"{packs['farm']},{packs['survey']}", "WEED_LOAD_EXAMPLES": "0"}
    yield from serving(tmp_path_factory.mktemp("tiles") / "data", env)


@pytest.fixture
def http(srv: Server) -> Iterator[httpx.Client]:
    """A client of the imagery server."""
    with srv.client() as c:
        yield c


def test_list_names_format_bounds_zoom_and_attribution(http: httpx.Client) -> None:
    packs = {p["name"]: p for p in http.get("/api/tiles").json()["packs"]}
    assert set(packs) == {"farm-ortho", "survey"}
    farm, survey = packs["farm-ortho"], packs["survey"]
    assert (farm["format"], survey["format"]) == ("mbtiles", "pmtiles")
    assert farm["title"] == "Farm ortho" and survey["title"] == "Survey 2026"
    assert farm["attribution"] == "Farm ortho imagery (test)"
    assert (farm["min_zoom"], farm["max_zoom"]) == (15, 18)
    assert survey["bounds"] == pytest.approx([-2.08, 51.15, -1.98, 51.21], abs=1e-6)
    assert farm["url"] == "/tiles/farm-ortho/{z}/{x}/{y}.png"
    assert not farm["uploaded"]


@pytest.mark.parametrize("pack", ["farm-ortho", "survey"])
def test_every_tile_comes_back_as_written(
    http: httpx.Client, tiles: dict[str, dict[tuple[int, int, int], bytes]], pack: str
) -> None:
    # Each tile of a zoom differs, so a wrong row flip (MBTiles counts rows from the south)
    # would answer another tile's bytes or a 404.
    for (z, x, y), data in tiles[pack].items():
        r = http.get(f"/tiles/{pack}/{z}/{x}/{y}.png")
        assert r.status_code == 200, (z, x, y, r.text)
        assert r.content == data
        assert r.headers["content-type"] == "image/png"
        assert "max-age" in r.headers["cache-control"]


def test_etag_revalidates_with_304(http: httpx.Client, tiles: dict[str, dict]) -> None:
    z, x, y = next(iter(tiles["farm-ortho"]))
    first = http.get(f"/tiles/farm-ortho/{z}/{x}/{y}.png")
    again = http.get(
        f"/tiles/farm-ortho/{z}/{x}/{y}.png", headers={"If-None-Match": first.headers["etag"]}
    )
    assert again.status_code == 304 and again.content == b""


def test_missing_tile_wrong_type_and_unknown_pack_are_404s(http: httpx.Client) -> None:
    r = http.get("/tiles/farm-ortho/3/1/1.png")
    assert r.status_code == 404 and "no tile 3/1/1" in r.json()["detail"]["message"]
    r = http.get("/tiles/farm-ortho/15/16000/10000.jpg")
    assert r.status_code == 404 and ".png tiles" in r.json()["detail"]["message"]
    r = http.get("/tiles/nowhere/1/0/0.png")
    assert r.status_code == 404 and "farm-ortho, survey" in r.json()["detail"]["message"]
    assert http.get("/tiles/survey/40/0/0.png").status_code == 404


def test_pmtiles_file_answers_range_requests(http: httpx.Client, packs: dict[str, Path]) -> None:
    whole = packs["survey"].read_bytes()
    r = http.get("/tiles/survey.pmtiles", headers={"Range": "bytes=0-126"})
    assert r.status_code == 206
    assert r.content == whole[:127] and r.content.startswith(b"PMTiles\x03")
    assert r.headers["content-range"] == f"bytes 0-126/{len(whole)}"
    r = http.get("/tiles/survey.pmtiles", headers={"Range": f"bytes={len(whole) - 10}-"})
    assert r.status_code == 206 and r.content == whole[-10:]
    assert http.get("/tiles/farm-ortho.pmtiles").status_code == 404


def test_a_range_the_file_cannot_answer_gets_the_error_shape(
    http: httpx.Client, packs: dict[str, Path]
) -> None:
    size = packs["survey"].stat().st_size
    r = http.get("/tiles/survey.pmtiles", headers={"Range": f"bytes={size + 5}-"})
    assert r.status_code == 416 and r.headers["content-range"] == f"bytes */{size}"
    assert f"outside survey.pmtiles ({size} bytes)" in r.json()["detail"]["message"]
    r = http.get("/tiles/survey.pmtiles", headers={"Range": "lines=1-2"})
    assert r.status_code == 400 and "Only support bytes range" in r.json()["detail"]["message"]


def test_openapi_declares_the_tile_answers(http: httpx.Client) -> None:
    paths = http.get("/openapi.json").json()["paths"]
    tile = paths["/tiles/{name}/{z}/{x}/{y}.{ext}"]["get"]["responses"]
    assert set(tile["200"]["content"]) == {"image/png", "image/jpeg", "image/webp"}
    assert {"304", "404"} <= set(tile)
    whole = paths["/tiles/{name}.pmtiles"]["get"]["responses"]
    assert set(whole["200"]["content"]) == {"application/vnd.pmtiles"}
    assert "multipart/byteranges" in whole["206"]["content"] and {"404", "416"} <= set(whole)
    assert {"404", "409"} <= set(paths["/api/tiles/{name}"]["delete"]["responses"])
    assert {"413", "415", "422"} <= set(paths["/api/tiles"]["post"]["responses"])


def test_upload_is_listed_served_and_deleted(
    http: httpx.Client, srv: Server, tmp_path: Path
) -> None:
    src = tmp_path / "field.mbtiles"
    written = make_mbtiles(src, (90, 90, 200), name="Field")
    # A path in the file name never reaches the file system: the pack is named by the server.
    r = http.post("/api/tiles", files={"file": ("../../../escape/field.mbtiles", src.read_bytes())})
    assert r.status_code == 201, r.text
    name = r.json()["name"]
    assert name == "field" and r.json()["uploaded"]
    assert (srv.data_dir / "tiles" / "field.mbtiles").is_file()
    assert not (srv.data_dir.parent / "escape").exists()
    (z, x, y), data = next(iter(written.items()))
    assert http.get(f"/tiles/{name}/{z}/{x}/{y}.png").content == data
    # A second upload of the same name gets a name of its own.
    again = http.post("/api/tiles", files={"file": ("field.mbtiles", src.read_bytes())})
    assert again.json()["name"] == "field-2"
    assert http.delete(f"/api/tiles/{name}").status_code == 204
    assert http.delete("/api/tiles/field-2").status_code == 204
    assert not (srv.data_dir / "tiles" / "field.mbtiles").exists()
    assert http.get(f"/tiles/{name}/{z}/{x}/{y}.png").status_code == 404
    r = http.delete("/api/tiles/survey")
    assert r.status_code == 409 and "--tiles" in r.json()["detail"]["message"]


def _vector_mbtiles(path: Path) -> None:
    db = sqlite3.connect(path)
    db.execute("CREATE TABLE metadata (name TEXT, value TEXT)")
    db.execute("CREATE TABLE tiles (zoom_level, tile_column, tile_row, tile_data BLOB)")
    db.execute("INSERT INTO metadata VALUES ('format', 'pbf')")
    db.commit()
    db.close()


def _plain_sqlite(path: Path) -> None:
    db = sqlite3.connect(path)
    db.execute("CREATE TABLE notes (text TEXT)")
    db.commit()
    db.close()


def _truncated_pmtiles(path: Path) -> None:
    make_pmtiles(path, (1, 2, 3))
    path.write_bytes(path.read_bytes()[:200])


def _vector_pmtiles(path: Path) -> None:
    make_pmtiles(path, (1, 2, 3), tile_type=TileType.MVT)


@pytest.mark.parametrize(
    ("maker", "expected"),
    [
        (lambda p: p.write_text("just some text\n"), "neither an MBTiles (SQLite) nor a PMTiles"),
        (_plain_sqlite, "needs the tables ['metadata', 'tiles']"),
        (_vector_mbtiles, "vector tiles"),
        (_vector_pmtiles, "vector tiles"),
        (_truncated_pmtiles, "not a readable PMTiles"),
        (lambda p: p.write_bytes(b"SQLite format 3\x00" + b"\xff" * 600), "not a readable"),
    ],
    ids=["text", "sqlite-no-tiles", "vector-mbtiles", "vector-pmtiles", "truncated", "garbled"],
)
def test_hostile_uploads_are_refused_with_the_reason(
    http: httpx.Client, srv: Server, tmp_path: Path, maker, expected: str
) -> None:
    bad = tmp_path / "bad.pack"
    maker(bad)
    before = http.get("/api/tiles").json()
    r = http.post("/api/tiles", files={"file": ("bad.pack", bad.read_bytes())})
    assert r.status_code == 422, r.text
    detail = r.json()["detail"]
    assert expected in detail["message"] and detail["message"].startswith("bad.pack")
    assert detail["problems"][0]["file"] == "bad.pack"
    assert str(srv.data_dir) not in r.text and "Traceback" not in r.text
    assert http.get("/api/tiles").json() == before
    assert not list((srv.data_dir / "tmp").glob("*.part"))
    assert not (srv.data_dir / "tiles" / "bad.mbtiles").exists()


def test_upload_without_a_file_is_a_4xx(http: httpx.Client) -> None:
    r = http.post("/api/tiles", files={"other": ("x", b"1")})
    assert r.status_code == 422 and "file" in r.json()["detail"]["message"]


def test_serve_refuses_a_bad_tiles_file_with_its_name(tmp_path: Path) -> None:
    bad = tmp_path / "notes.mbtiles"
    bad.write_text("not imagery")
    weed = Path(sys.executable).with_name("weed")
    done = subprocess.run(
        [str(weed), "serve", "--data", str(tmp_path / "d"), "--tiles", str(bad)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 2
    assert "notes.mbtiles: neither an MBTiles (SQLite) nor a PMTiles file" in done.stderr


def test_upload_over_the_size_cap_is_a_413_and_nothing_is_kept(tmp_path: Path) -> None:
    src = tmp_path / "big.mbtiles"
    make_mbtiles(src, (5, 5, 5))
    server = start_server(tmp_path / "data", {"WEED_MAX_TILE_UPLOAD_BYTES": "20000"})
    try:
        with server.client() as c:
            assert src.stat().st_size > 20000
            r = c.post("/api/tiles", files={"file": ("big.mbtiles", src.read_bytes())})
            assert r.status_code == 413, r.text
            assert c.get("/api/tiles").json() == {"packs": []}
        kept = server.data_dir / "tiles"
        assert not kept.exists() or not any(kept.iterdir())
        assert not list((server.data_dir / "tmp").glob("*.part"))
    finally:
        server.stop()
