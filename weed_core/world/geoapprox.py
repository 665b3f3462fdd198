"""A fast local -> geodetic conversion for the simulator's hot loop.

A pyproj call costs tens of microseconds; at 1000x real time a simulated second has one
millisecond of wall time, so four GPS fixes a second through pyproj would eat a fifth of it.
We fit a cubic polynomial in (x, y) to :meth:`LocalFrame.to_geodetic_array` over the mission's
extent once per run and evaluate it in plain Python afterwards (sub-millimetre within a few km).
"""

from __future__ import annotations

import numpy as np

from weed_core.geo import LocalFrame

_DEGREE = 3  # to_geodetic spells out the powers up to this degree
_Ten = tuple[float, float, float, float, float, float, float, float, float, float]


def _terms(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    cols = [x**i * y**j for i in range(_DEGREE + 1) for j in range(_DEGREE + 1 - i)]
    return np.stack(cols, axis=-1)


class GeoApprox:
    """Cubic fit of latitude/longitude over a square of half-size ``half_extent_m``."""

    def __init__(self, frame: LocalFrame, half_extent_m: float) -> None:
        self.frame = frame
        self.scale_m = max(half_extent_m, 100.0)
        g = np.linspace(-1.0, 1.0, 13)
        gx, gy = np.meshgrid(g, g)
        xs, ys = gx.ravel() * self.scale_m, gy.ravel() * self.scale_m
        lat, lon = frame.to_geodetic_array(xs, ys)
        a = _terms(gx.ravel(), gy.ravel())
        self._lat0, self._lon0 = frame.origin_lat, frame.origin_lon
        clat, *_ = np.linalg.lstsq(a, lat - self._lat0, rcond=None)
        clon, *_ = np.linalg.lstsq(a, lon - self._lon0, rcond=None)
        # ten coefficients each, in the order of _terms: (i, j) = (0,0) (0,1) (0,2) (0,3) (1,0)
        # (1,1) (1,2) (2,0) (2,1) (3,0), for u**i * v**j
        a0, a1, a2, a3, a4, a5, a6, a7, a8, a9 = (float(c) for c in clat)
        b0, b1, b2, b3, b4, b5, b6, b7, b8, b9 = (float(c) for c in clon)
        self._clat: _Ten = (a0, a1, a2, a3, a4, a5, a6, a7, a8, a9)
        self._clon: _Ten = (b0, b1, b2, b3, b4, b5, b6, b7, b8, b9)

    def to_geodetic(self, x_m: float, y_m: float) -> tuple[float, float]:
        """Convert a local point (metres) to (lat, lon) degrees; exact pyproj outside the fit."""
        u, v = x_m / self.scale_m, y_m / self.scale_m
        if abs(u) > 1.0 or abs(v) > 1.0:
            return self.frame.to_geodetic(x_m, y_m)
        # spelled out (a loop over the terms cost 1.6 us a call compiled, 0.1 us now), each sum
        # in the order of _terms, so the result has the bits of the generic loop
        u2 = u * u
        u3 = u2 * u
        v2 = v * v
        v3 = v2 * v
        uv, uv2, u2v = u * v, u * v2, u2 * v
        a0, a1, a2, a3, a4, a5, a6, a7, a8, a9 = self._clat
        b0, b1, b2, b3, b4, b5, b6, b7, b8, b9 = self._clon
        lat = self._lat0 + a0
        lat = lat + a1 * v + a2 * v2 + a3 * v3 + a4 * u + a5 * uv + a6 * uv2
        lat = lat + a7 * u2 + a8 * u2v + a9 * u3
        lon = self._lon0 + b0
        lon = lon + b1 * v + b2 * v2 + b3 * v3 + b4 * u + b5 * uv + b6 * uv2
        lon = lon + b7 * u2 + b8 * u2v + b9 * u3
        return lat, lon
