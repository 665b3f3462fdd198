"""The HTTP import's choices for files of only points or only areas, and merging into a mission.

Files are other tools' test data (``tests/data/formats/sourced``; see its ``SOURCES.md``).
"""

from __future__ import annotations

from pathlib import Path

import httpx
from api_samples import small_mission

SOURCED = Path(__file__).resolve().parents[1] / "data" / "formats" / "sourced"
RING = [  # PolygonGood.kml's ring (lat, lon), as the file writes it, without the closing point
    (47.65965281788451, -122.1059149362712),
    (47.66002598220988, -122.1044593196253),
    (47.66034166158975, -122.1047336695092),
    (47.6599810708829, -122.1061470943783),
]


def _upload(client: httpx.Client, name: str, query: str = "", **kw: object) -> httpx.Response:
    data = (SOURCED / name).read_bytes()
    return client.post(
        f"/api/missions/import{query}", files={"file": (Path(name).name, data)}, **kw
    )  # type: ignore[arg-type]


def test_points_only_file_as_points_of_interest_named_after_the_whole_stem(
    client: httpx.Client,
) -> None:
    r = _upload(client, "togeojson/wpt.gpx.geojson", "?points=poi")
    assert r.status_code == 201, r.text
    body = r.json()
    mission = body["mission"]
    assert len(mission["points_of_interest"]) == 40
    first = mission["points_of_interest"][0]
    assert (first["lat"], first["lon"]) == (51.197953, 6.679844)
    assert mission["routes"][0]["id"] == "placeholder"
    assert mission["name"] == "wpt"
    kinds = [c["message"] for c in body["changes"]]
    assert any("kept as points of interest" in m for m in kinds)
    r = _upload(client, "gpxpy/gpx1.1_with_extensions.gpx")
    assert r.status_code == 201, r.text
    assert r.json()["mission"]["name"] == "gpx1.1_with_extensions"
    wp = r.json()["mission"]["routes"][0]["waypoints"][0]
    assert (wp["lat"], wp["lon"]) == (12.3, 45.6)
    bad = _upload(client, "togeojson/wpt.gpx", "?points=everything")
    assert bad.status_code == 422 and "points" in bad.text


def test_polygon_only_file_merged_into_a_stored_mission(client: httpx.Client) -> None:
    created = client.post("/api/missions", json=small_mission("merge target"))
    assert created.status_code == 201, created.text
    ident, etag = created.json()["id"], created.headers["etag"]
    r = _upload(client, "qgroundcontrol/PolygonGood.kml", f"?polygons=nogo&into={ident}")
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["id"] == ident and body["revision"] == 2
    mission = body["mission"]
    assert mission["name"] == "merge target"
    assert [r["id"] for r in mission["routes"]] == ["primary"]
    (area,) = mission["nogo"]
    assert [(p["lat"], p["lon"]) for p in area["points"]] == RING
    assert body["changes"][-1]["message"] == "merged into mission 'merge target': 1 no-go area(s)"
    stored = client.get(f"/api/missions/{ident}").json()
    assert stored["revision"] == 2 and len(stored["mission"]["nogo"]) == 1
    # The revision the editor had is gone: a merge naming it is refused, nothing is lost.
    stale = _upload(
        client,
        "qgroundcontrol/PolygonGood.kml",
        f"?polygons=geofence&into={ident}",
        headers={"If-Match": etag},
    )
    assert stale.status_code == 412, stale.text
    assert client.get(f"/api/missions/{ident}").json()["mission"].get("geofence") is None
    fence = _upload(
        client,
        "qgroundcontrol/PolygonGood.kml",
        f"?polygons=geofence&into={ident}",
        headers={"If-Match": r.headers["etag"]},
    )
    assert fence.status_code == 200, fence.text
    points = fence.json()["mission"]["geofence"]["points"]
    assert [(p["lat"], p["lon"]) for p in points] == RING
    missing = _upload(client, "qgroundcontrol/PolygonGood.kml", "?into=no-such-mission")
    assert missing.status_code == 404
