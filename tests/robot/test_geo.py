"""LocalFrame: true ENU at the origin, round trip within 1 mm within 10 km."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from weed_core.geo import LocalFrame, bearing_deg, destination, distance_m

ORIGIN = (51.18, -2.03)


def test_origin_maps_to_zero_and_north_is_plus_y() -> None:
    f = LocalFrame(*ORIGIN)
    x, y = f.to_local(*ORIGIN)
    assert abs(x) < 1e-9 and abs(y) < 1e-9
    lat, lon = destination(*ORIGIN, 0.0, 500.0)
    x, y = f.to_local(lat, lon)
    assert abs(x) < 1e-6 and abs(y - 500.0) < 0.01
    lat, lon = destination(*ORIGIN, 90.0, 500.0)
    x, y = f.to_local(lat, lon)
    assert abs(x - 500.0) < 0.01


@settings(max_examples=300, deadline=None)
@given(
    bearing=st.floats(0, 360, exclude_max=True),
    dist=st.floats(0, 10_000),
    olat=st.floats(-80, 80),
    olon=st.floats(-179, 179),
)
def test_round_trip_within_1_mm_within_10_km(
    bearing: float, dist: float, olat: float, olon: float
) -> None:
    f = LocalFrame(olat, olon)
    lat, lon = destination(olat, olon, bearing, dist)
    x, y = f.to_local(lat, lon)
    lat2, lon2 = f.to_geodetic(x, y)
    assert distance_m(lat, lon, lat2, lon2) < 1e-3
    # ENU distance agrees with the geodesic to well within a metre per 10 km
    assert abs(math.hypot(x, y) - dist) < 0.5


def test_arrays_match_scalars() -> None:
    f = LocalFrame(*ORIGIN)
    lats = np.array([51.18, 51.19, 51.17])
    lons = np.array([-2.03, -2.02, -2.05])
    xs, ys = f.to_local_array(lats, lons)
    for la, lo, x, y in zip(lats, lons, xs, ys, strict=True):
        assert np.allclose(f.to_local(la, lo), (x, y))
    la2, lo2 = f.to_geodetic_array(xs, ys)
    assert np.allclose(la2, lats, atol=1e-10) and np.allclose(lo2, lons, atol=1e-10)


def test_bearing_east_is_90() -> None:
    lat, lon = destination(*ORIGIN, 90.0, 100.0)
    assert abs(bearing_deg(*ORIGIN, lat, lon) - 90.0) < 1e-6
