"""Issue 12 cases 1-2: small hostile inputs are refused early, with a 4xx naming the limit.

Every hostile file is generated here (never a committed blob) and sent to a real server.
Time and memory per case are what ``bench/bench_hostile.py`` measures; these tests check
the answers, and that nothing already stored is lost.
"""

from __future__ import annotations

import base64
import io
import os
import zipfile

import httpx
import pytest
from api_samples import small_mission
from api_server import Server


def _coords(n: int) -> bytes:
    return b",".join([b"[0,0]"] * n)


def _line_feature(coords: bytes) -> bytes:
    return (
        b'{"type":"Feature","properties":{"role":"route","name":"r"},'
        b'"geometry":{"type":"LineString","coordinates":[' + coords + b"]}}"
    )


def _collection(features: list[bytes]) -> bytes:
    return b'{"type":"FeatureCollection","features":[' + b",".join(features) + b"]}"


def _kmz(entries: dict[str, bytes]) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, body in entries.items():
            archive.writestr(name, body)
    return buf.getvalue()


HOSTILE_FILES = {
    # A 5.7 MiB GeoJSON line of a million coordinates took 4 s and +384 MB.
    "geojson-million-coordinates": (
        "line.geojson",
        lambda: _collection([_line_feature(_coords(1_000_000))]),
        "holds more than 1000000 values",
    ),
    # The same million spread over 100 lines of 10,000 (each under the per-line limit).
    "geojson-spread-coordinates": (
        "spread.geojson",
        lambda: _collection([_line_feature(_coords(10_000))] * 100),
        "holds more than 1000000 values",
    ),
    "geojson-long-line": (
        "long.geojson",
        lambda: _collection([_line_feature(_coords(100_000))]),
        "a list or object holds 100000 members; the limit is",
    ),
    "json-deep-nesting": ("deep.mission.json", lambda: b"[" * 50_000 + b"]" * 50_000, "nested"),
    "plan-many-items": (
        "many.plan",
        lambda: b'{"fileType":"Plan","mission":{"items":[' + b",".join([b"{}"] * 200_000) + b"]}}",
        "a list or object holds 200000 members",
    ),
    # A 15 MiB KML of 3.9 M empty elements took 35 s and +290 MB.
    "kml-millions-of-elements": (
        "empty.kml",
        lambda: b"<kml>" + b"<a/>" * 3_900_000 + b"</kml>",
        "holds more than 250000 XML elements",
    ),
    "gpx-deep-nesting": (
        "deep.gpx",
        lambda: b"<gpx>" + b"<e>" * 5000 + b"</e>" * 5000 + b"</gpx>",
        "nested too deeply: XML past 32 levels",
    ),
    "gpx-with-dtd": (
        "dtd.gpx",
        lambda: b'<?xml version="1.0"?><!DOCTYPE gpx [<!ENTITY a "aaaa">]><gpx>&a;</gpx>',
        "DTD is refused",
    ),
    "kmz-zip-bomb-ratio": (
        "bomb.kmz",
        lambda: _kmz({"doc.kml": b"<kml>" + b" " * 40_000_000 + b"</kml>"}),
        "compression ratio",
    ),
    "kmz-declared-too-large": (
        "huge.kmz",
        lambda: _kmz({f"part{i}.kml": b" " * 20_000_000 for i in range(3)}),
        "expands to",
    ),
    "kmz-too-many-entries": (
        "entries.kmz",
        lambda: _kmz({f"e{i}.txt": b"" for i in range(1500)}),
        "1500 entries; the limit is 1000",
    ),
    "kmz-kml-inside-too-many-elements": (
        "inside.kmz",
        # Random text in a comment keeps the ratio low: the element count is what is refused.
        lambda: _kmz(
            {
                "doc.kml": b"<kml><!--"
                + base64.b64encode(os.urandom(300_000))
                + b"-->"
                + b"<a/>" * 300_000
                + b"</kml>"
            }
        ),
        "holds more than 250000 XML elements",
    ),
    "wpl-too-many-lines": (
        "lines.waypoints",
        lambda: b"QGC WPL 110\n" + b"0\t0\t0\t16\t0\t0\t0\t0\t51\t-2\t0\t1\n" * 100_000,
        "lines; the limit is",
    ),
}


@pytest.mark.parametrize("case", sorted(HOSTILE_FILES))
def test_hostile_file_is_refused_naming_the_limit(client: httpx.Client, case: str) -> None:
    filename, make, expected = HOSTILE_FILES[case]
    before = client.get("/api/missions").json()
    r = client.post("/api/missions/import", files={"file": (filename, make())})
    assert r.status_code in (413, 422), r.text[:300]
    detail = r.json()["detail"]
    assert expected in detail["message"], detail
    assert filename in detail["message"]
    problem = detail["problems"][0]
    assert problem["file"].startswith(filename)
    assert "/" not in detail["message"].replace(filename, "")  # no server path
    assert client.get("/api/missions").json() == before  # nothing stored, nothing lost


def test_hostile_json_body_is_refused_before_validation(client: httpx.Client) -> None:
    mission = small_mission()
    body = httpx.Request("POST", "/", json=mission).content
    pairs = b",".join([b'{"lat":51.18,"lon":-2.03}'] * 200_000)
    hostile = body.replace(b'"waypoints":[', b'"waypoints":[' + pairs + b",", 1)
    r = client.post("/api/missions", content=hostile, headers={"content-type": "application/json"})
    assert r.status_code == 413, r.text[:300]
    assert "a list or object holds 200003 members" in r.json()["detail"]["message"]


def test_a_body_that_is_not_json_is_415(client: httpx.Client) -> None:
    r = client.post("/api/missions", content=b"<x/>", headers={"content-type": "text/xml"})
    assert r.status_code == 415
    assert "application/json" in r.json()["detail"]["message"]


def test_two_hundred_thousand_form_fields_are_refused_at_the_part_cap(server: Server) -> None:
    boundary = b"xyz"
    part = b"--xyz\r\nContent-Disposition: form-data; name=a\r\n\r\n1\r\n"
    body = part * 200_000 + b"--xyz--\r\n"
    with server.client() as c:
        r = c.post(
            "/api/missions/import",
            content=body,
            headers={"content-type": "multipart/form-data; boundary=" + boundary.decode()},
        )
    assert r.status_code == 413
    assert "more than 16 parts" in r.json()["detail"]["message"]


def test_an_oversized_part_header_is_refused(client: httpx.Client) -> None:
    body = (
        b"--xyz\r\nContent-Disposition: form-data; name=file; filename=a.gpx\r\nX-Pad: "
        + b"p" * 20_000
        + b"\r\n\r\n<gpx/>\r\n--xyz--\r\n"
    )
    r = client.post(
        "/api/missions/import",
        content=body,
        headers={"content-type": "multipart/form-data; boundary=xyz"},
    )
    assert r.status_code == 413
    assert "too many or too long headers" in r.json()["detail"]["message"]


@pytest.mark.parametrize("revision", ["99999999999999999999", str(2**63), "0", "-1"])
def test_revision_out_of_sqlite_range_is_a_4xx(client: httpx.Client, revision: str) -> None:
    ident = client.post("/api/missions", json=small_mission("range")).json()["id"]
    r = client.get(f"/api/missions/{ident}/revisions/{revision}")
    assert r.status_code == 422, r.text
    assert r.json()["detail"]["problems"][0]["field"] == "revision"
    r = client.post(
        f"/api/missions/{ident}/revisions/{revision}/restore", headers={"If-Match": "*"}
    )
    assert r.status_code == 422, r.text


def test_largest_sqlite_revision_is_a_plain_404(client: httpx.Client) -> None:
    ident = client.post("/api/missions", json=small_mission("range")).json()["id"]
    r = client.get(f"/api/missions/{ident}/revisions/{2**63 - 1}")
    assert r.status_code == 404
    assert "has no revision" in r.json()["detail"]["message"]


def test_if_match_with_a_huge_revision_is_412(client: httpx.Client) -> None:
    ident = client.post("/api/missions", json=small_mission("range")).json()["id"]
    r = client.put(
        f"/api/missions/{ident}",
        json=small_mission("range"),
        headers={"If-Match": f'"{ident}-99999999999999999999"'},
    )
    assert r.status_code == 412
    assert r.json()["detail"]["current_revision"] == 1
