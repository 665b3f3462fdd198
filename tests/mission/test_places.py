"""The place parser: decimal, DMS, UTM and MGRS read to the numbers pyproj gives."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pyproj import Transformer

from weed_core.places import PlaceError, parse_place

LAT, LON = 51.18, -2.03  # 51°10'48"N 2°01'48"W


@pytest.mark.parametrize(
    "text",
    [
        "51.18, -2.03",
        "51.18 -2.03",
        "51.18N 2.03W",
        "N51.18 W2.03",
        "51.18° N, 2.03° W",
        "51°10'48\"N 2°01'48\"W",
        "51°10′48″N 2°01′48″W",
        "51 10 48 N 2 1 48 W",
        "51d10m48s N, 2d1m48s W",
        "51d10m48s, -2d1m48s",
        "51°10.8'N 2°1.8'W",
        "51:10:48N 2:01:48W",
        "2°01'48\"W 51°10'48\"N",
        "  51° 10' 48'' n   2° 1' 48'' w ",
    ],
)
def test_degree_notations_all_read_copehill_down(text: str) -> None:
    place = parse_place(text)
    assert place.lat == pytest.approx(LAT, abs=1e-9)
    assert place.lon == pytest.approx(LON, abs=1e-9)


def test_south_and_west_are_negative() -> None:
    place = parse_place("33 54 S 18 25 30 E")
    assert (place.lat, place.lon) == pytest.approx((-33.9, 18.425))
    assert place.kind == "dms"
    assert parse_place("-33.9 18.4").kind == "decimal"


def _utm(lat: float, lon: float) -> tuple[int, float, float]:
    zone = int((lon + 180) // 6) + 1
    epsg = (32600 if lat >= 0 else 32700) + zone
    e, n = Transformer.from_crs(4326, epsg, always_xy=True).transform(lon, lat)
    return zone, e, n


def _band(lat: float) -> str:
    return "CDEFGHJKLMNPQRSTUVWX"[min(int((lat + 80) // 8), 19)]


@settings(max_examples=60, deadline=None)
@given(st.floats(-79.5, 83.5), st.floats(-179.5, 179.5))
def test_utm_text_reads_back_to_the_point_pyproj_projected(lat: float, lon: float) -> None:
    zone, e, n = _utm(lat, lon)
    if not 100_000 <= e <= 900_000 or (_band(lat) >= "N") != (lat >= 0):
        return  # off the zone's usable width, or a latitude rounding onto the equator
    place = parse_place(f"{zone}{_band(lat)} {e:.3f} {n:.3f}")
    assert place.kind == "utm"
    assert (place.lat, place.lon) == pytest.approx((lat, lon), abs=1e-7)


def test_utm_with_metre_suffixes_and_hemisphere_letter() -> None:
    zone, e, n = _utm(LAT, LON)
    assert zone == 30
    for text in (f"30U {e:.2f}mE {n:.2f}mN", f"30N {e:.2f} {n:.2f}", f"30 U {e:.2f} {n:.2f}"):
        place = parse_place(text)
        assert (place.lat, place.lon) == pytest.approx((LAT, LON), abs=1e-6), text


def test_mgrs_matches_the_utm_metres_pyproj_projects() -> None:
    # 30U WB 85000 70000 is UTM 30U 585000 5670000 (column W = 5th 100 km square, row B).
    expected = Transformer.from_crs(32630, 4326, always_xy=True).transform(585000.5, 5670000.5)
    for text in ("30UWB8500070000", "30U WB 85000 70000", "30uwb 85000 70000"):
        place = parse_place(text)
        assert place.kind == "mgrs"
        assert (place.lon, place.lat) == pytest.approx(expected, abs=1e-8)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "type coordinates"),
        ("Copehill Down", "holds no coordinates"),
        ("91, 0", "latitude 91 is outside"),
        ("0, 200", "longitude 200 is outside"),
        ("51 70 0 N 2 0 0 W", "minutes 70 must be below 60"),
        ("51.5N 2.0N", "one latitude (N/S) and one longitude (E/W)"),
        ("-51.5S 2W", "both negative and S"),
        ("51.5 2.1 3", "cannot tell latitude from longitude"),
        ("30U 585000 1000000", "lies in latitude band P, not U"),
        ("61U 585000 5670000", "zone 61 is not 1-60"),
        ("30U 50000 5670000", "easting 50000 m is outside"),
        ("30UWB850007000", "same number of digits"),
        ("51.1.2, 3", "is not degrees"),
    ],
)
def test_unreadable_text_says_what_is_wrong(text: str, message: str) -> None:
    with pytest.raises(PlaceError, match=message.replace("(", r"\(").replace(")", r"\)")):
        parse_place(text)
