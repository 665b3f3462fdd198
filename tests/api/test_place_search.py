"""``GET /api/places`` through a real server: coordinates in, WGS84 out, 422 with the reason."""

from __future__ import annotations

import httpx
import pytest
from pyproj import Transformer


def test_dms_reads_to_degrees(client: httpx.Client) -> None:
    r = client.get("/api/places", params={"q": "51°10'48\"N 2°01'48\"W"})
    assert r.status_code == 200
    body = r.json()
    assert body["kind"] == "dms"
    assert (body["lat"], body["lon"]) == pytest.approx((51.18, -2.03))


def test_utm_matches_pyproj(client: httpx.Client) -> None:
    lon, lat = Transformer.from_crs(32630, 4326, always_xy=True).transform(585000, 5670000)
    body = client.get("/api/places", params={"q": "30U 585000 5670000"}).json()
    assert body["kind"] == "utm"
    assert (body["lat"], body["lon"]) == pytest.approx((lat, lon), abs=1e-9)


def test_unreadable_text_is_a_422_naming_the_query(client: httpx.Client) -> None:
    r = client.get("/api/places", params={"q": "Salisbury Plain"})
    assert r.status_code == 422
    detail = r.json()["detail"]
    assert "'Salisbury Plain'" in detail["message"] and "no coordinates" in detail["message"]
    assert detail["problems"][0]["field"] == "q"
    assert client.get("/api/places").status_code == 422
