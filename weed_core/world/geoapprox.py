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
        self._powers = [(i, j) for i in range(_DEGREE + 1) for j in range(_DEGREE + 1 - i)]
        self._clat = [float(c) for c in clat]
        self._clon = [float(c) for c in clon]

    def to_geodetic(self, x_m: float, y_m: float) -> tuple[float, float]:
        """Convert a local point (metres) to (lat, lon) degrees; exact pyproj outside the fit."""
        u, v = x_m / self.scale_m, y_m / self.scale_m
        if abs(u) > 1.0 or abs(v) > 1.0:
            return self.frame.to_geodetic(x_m, y_m)
        lat, lon = self._lat0, self._lon0
        pu, pv = [1.0, u, u * u, u * u * u], [1.0, v, v * v, v * v * v]  # no float ** per term
        for (i, j), a, b in zip(self._powers, self._clat, self._clon, strict=True):
            t = pu[i] * pv[j]
            lat += a * t
            lon += b * t
        return lat, lon
