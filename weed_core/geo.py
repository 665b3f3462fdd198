"""Geodesy: WGS84 latitude/longitude <-> local ENU metres at a mission origin.

The local frame is a true East-North-Up frame: geodetic -> geocentric (``cart``) -> topocentric
at the origin, with ``+datum=WGS84`` (``+ellps=WGS84`` alone silently gives a ballpark transform).
Heights are taken as zero on the ellipsoid; the z that comes out is dropped, which costs well
under a millimetre of horizontal error within 10 km of the origin.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt
from pyproj import Geod, Transformer

_GEOD = Geod(ellps="WGS84")

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class LocalFrame:
    """Local ENU frame (x east, y north, metres) with its origin at ``(origin_lat, origin_lon)``."""

    origin_lat: float
    origin_lon: float
    _fwd: Transformer = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not (-90.0 <= self.origin_lat <= 90.0 and -180.0 <= self.origin_lon <= 180.0):
            raise ValueError(f"origin out of range: lat {self.origin_lat}, lon {self.origin_lon}")
        pipeline = (
            "+proj=pipeline +step +proj=axisswap +order=2,1 +step +proj=unitconvert "
            "+xy_in=deg +xy_out=rad +step +proj=cart +datum=WGS84 "
            f"+step +proj=topocentric +datum=WGS84 +lat_0={self.origin_lat!r} "
            f"+lon_0={self.origin_lon!r} +h_0=0"
        )
        object.__setattr__(self, "_fwd", Transformer.from_pipeline(pipeline))

    def to_local(self, lat: float, lon: float) -> tuple[float, float]:
        """Convert one latitude/longitude (degrees) to local (x east, y north), metres."""
        x, y, _ = self._fwd.transform(lat, lon, 0.0)
        return float(x), float(y)

    def to_geodetic(self, x_m: float, y_m: float) -> tuple[float, float]:
        """Convert one local point (x east, y north), metres, to (lat, lon) in degrees.

        Inverts :meth:`to_local` for a point on the ellipsoid: the local point is lifted onto
        the ellipsoid's surface by solving for the height that makes the ellipsoidal height zero.
        """
        lat, lon = self.to_geodetic_array(np.array([x_m]), np.array([y_m]))
        return float(lat[0]), float(lon[0])

    def to_local_array(self, lat: FloatArray, lon: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Convert arrays of latitude/longitude (degrees) to local x, y arrays (metres)."""
        lat = np.asarray(lat, dtype=np.float64)
        lon = np.asarray(lon, dtype=np.float64)
        x, y, _ = self._fwd.transform(lat, lon, np.zeros_like(lat))
        return np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)

    def to_geodetic_array(self, x_m: FloatArray, y_m: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Convert arrays of local x, y (metres) to latitude/longitude arrays (degrees)."""
        x = np.asarray(x_m, dtype=np.float64)
        y = np.asarray(y_m, dtype=np.float64)
        # A point on the ellipsoid sits below the tangent plane by about d^2 / (2 R); iterate on
        # z so that the inverse lands on height zero (two rounds reach sub-micrometre).
        z = -(x * x + y * y) / (2.0 * 6_371_000.0)
        for _ in range(3):
            lat, lon, h = self._fwd.transform(x, y, z, direction="INVERSE")
            z = z - np.asarray(h, dtype=np.float64)
        lat, lon, _ = self._fwd.transform(x, y, z, direction="INVERSE")
        return np.asarray(lat, dtype=np.float64), np.asarray(lon, dtype=np.float64)


def distance_m(lat1: float, lon1: float, lat2: float, lon2: float) -> float:
    """Geodesic distance between two points on WGS84, metres."""
    _, _, d = _GEOD.inv(lon1, lat1, lon2, lat2)
    return float(d)


def bearing_deg(lat1: float, lon1: float, lat2: float, lon2: float) -> float:
    """Initial compass bearing from point 1 to point 2, degrees clockwise from north, [0, 360)."""
    az, _, _ = _GEOD.inv(lon1, lat1, lon2, lat2)
    return float(az) % 360.0


def destination(lat: float, lon: float, bearing: float, dist_m: float) -> tuple[float, float]:
    """Point reached from (lat, lon) going dist_m along compass bearing (degrees)."""
    lon2, lat2, _ = _GEOD.fwd(lon, lat, bearing, dist_m)
    return float(lat2), float(lon2)


def wrap_pi(angle_rad: float) -> float:
    """Wrap an angle to [-pi, pi)."""
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi
