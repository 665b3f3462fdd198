"""Every mission format through HTTP: export, re-import, hand-written files, broken files."""

from __future__ import annotations

import io
import json
import zipfile
from pathlib import Path
from typing import Any

import httpx
import pytest
from api_samples import small_mission

from weed_core.mission.formats import FORMATS

DATA = Path(__file__).resolve().parents[1] / "data" / "formats"


def rich_mission() -> dict[str, Any]:
    """A mission with a backup route, a scan and an obstacle, so lossy formats drop things."""
    m = small_mission("rich export", n=4)
    m["routes"][0]["waypoints"][2]["scan"] = {"sweep_deg": 360, "rate_deg_s": 45}
    backup = {
        "id": "backup",
        "name": "backup",
        "waypoints": [
            {"lat": 51.1801, "lon": -2.03},
            {"lat": 51.1802, "lon": -2.0298},
        ],
    }
    m["routes"].append(backup)
    m["obstacles"] = [
        {
            "id": "shed",
            "kind": "building",
            "points": [
                {"lat": 51.1795, "lon": -2.0301},
                {"lat": 51.1795, "lon": -2.0299},
                {"lat": 51.1797, "lon": -2.0299},
            ],
        }
    ]
    return m


@pytest.fixture(scope="module")
def rich_id(server: Any) -> str:
    with server.client() as c:
        r = c.post("/api/missions", json=rich_mission())
        assert r.status_code == 201, r.text
        ident: str = r.json()["id"]
        return ident


@pytest.mark.parametrize("fmt", sorted(FORMATS))
def test_export_then_import_each_format(client: httpx.Client, rich_id: str, fmt: str) -> None:
    r = client.get(f"/api/missions/{rich_id}/export", params={"format": fmt})
    assert r.status_code == 200, r.text
    spec = FORMATS[fmt]
    assert r.headers["content-type"].split(";")[0] == spec.media_type
    disposition = r.headers["content-disposition"]
    assert disposition.startswith("attachment;")
    filename = disposition.split('filename="')[1].rstrip('"')
    assert filename.startswith("rich-export") and filename.endswith(spec.extensions[0])
    dropped = json.loads(r.headers.get("x-weed-dropped", "[]"))
    if spec.lossless:
        assert dropped == []
    else:
        assert dropped, f"{fmt} keeps everything of a mission with obstacles and backups?"
    if fmt == "kmz":
        assert zipfile.is_zipfile(io.BytesIO(r.content))
    back = client.post("/api/missions/import", files={"file": (filename, r.content)})
    assert back.status_code == 201, back.text
    body = back.json()
    assert body["format"] == fmt
    primary = body["mission"]["routes"][0]["waypoints"]
    assert len(primary) == 4
    assert abs(primary[3]["lon"] - (-2.0297)) < 1e-6
    if spec.lossless:
        assert len(body["mission"]["routes"]) == 2
        assert body["mission"]["obstacles"][0]["id"] == "shed"


@pytest.mark.parametrize("name", ["rover-survey.plan", "rover.waypoints", "walk.gpx", "field.kml"])
def test_import_files_written_by_other_tools(client: httpx.Client, name: str) -> None:
    r = client.post("/api/missions/import", files={"file": (name, (DATA / name).read_bytes())})
    assert r.status_code == 201, r.text
    body = r.json()
    assert body["mission"]["routes"][0]["waypoints"]
    got = client.get(f"/api/missions/{body['id']}")
    assert got.json()["mission"] == body["mission"]


@pytest.mark.parametrize(
    ("name", "data"),
    [
        ("broken.plan", b'{"fileType": "Plan", "mission": {"items": [{"command": "x"}]}}'),
        ("garbage.kmz", b"PK\x03\x04 this is not a zip archive"),
        ("notes.docx", b"\x00\x01\x02 no mission here"),
        ("bad.gpx", b"<gpx><rte><rtept lat='north' lon='0'/></rte></gpx>"),
        (
            "evil.kml",
            b'<?xml version="1.0"?><!DOCTYPE k [<!ENTITY e SYSTEM "file:///etc/passwd">]>'
            b"<kml>&e;</kml>",
        ),
        ("empty.mission.json", b""),
    ],
)
def test_broken_files_are_refused_naming_the_file(
    client: httpx.Client, name: str, data: bytes
) -> None:
    r = client.post("/api/missions/import", files={"file": (name, data)})
    assert r.status_code in (400, 415, 422), (r.status_code, r.text)
    detail = r.json()["detail"]
    assert name in detail["message"]
    assert detail["problems"] and all(p["file"] == name for p in detail["problems"])
    assert "root:" not in r.text


FOREIGN = DATA / "foreign"


def test_import_returns_the_change_list_naming_plan_fields(client: httpx.Client) -> None:
    name = "qgc-rover-default-speeds.plan"
    r = client.post("/api/missions/import", files={"file": (name, (FOREIGN / name).read_bytes())})
    assert r.status_code == 201, r.text
    body = r.json()
    by_where = {c["where"]: c for c in body["changes"]}
    assert by_where["mission.cruiseSpeed"]["kind"] == "changed"
    assert "clamped to 2 m/s" in by_where["mission.cruiseSpeed"]["message"]
    assert by_where["mission.items[1].params[1]"]["kind"] == "changed"
    assert len(body["notes"]) == len(body["changes"])
    assert body["notes"][0] == "{where}: {kind}: {message}".format(**body["changes"][0])
    assert body["mission"]["routes"][0]["speed"] == "maximum"


def test_import_polygons_option_and_points_of_interest(client: httpx.Client) -> None:
    name = "multi-collection.geojson"
    data = (FOREIGN / name).read_bytes()
    r = client.post("/api/missions/import?polygons=nogo", files={"file": (name, data)})
    assert r.status_code == 201, r.text
    mission = r.json()["mission"]
    assert [a["id"] for a in mission["nogo"]] == ["7-1", "7-2"] and mission["obstacles"] == []
    (poi,) = mission["points_of_interest"]
    assert (poi["lat"], poi["lon"], poi["properties"]) == (51.294, -2.03, {"amenity": "bench"})
    bad = client.post("/api/missions/import?polygons=lake", files={"file": (name, data)})
    assert bad.status_code in (400, 422) and "polygons" in bad.text
