"""The replay's geometry: extruded obstacles, batched line sets, frustums."""

from __future__ import annotations

import math

import numpy as np
from shapely.geometry import Polygon

from app.replay import geometry as g


def _volume(mesh: g.Mesh) -> float:
    v = mesh.vertices.astype(np.float64)
    a, b, c = v[mesh.faces[:, 0]], v[mesh.faces[:, 1]], v[mesh.faces[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def test_prism_of_a_building_encloses_its_footprint_times_height() -> None:
    square = Polygon([(0, 0), (10, 0), (10, 5), (0, 5)])
    mesh = g.prism(square, 0.0, 6.0)
    assert math.isclose(_volume(mesh), 10 * 5 * 6, rel_tol=1e-5)
    assert mesh.vertices[:, 2].min() == 0.0 and mesh.vertices[:, 2].max() == 6.0


def test_prism_of_a_concave_polygon_keeps_the_notch_open() -> None:
    ell = Polygon([(0, 0), (4, 0), (4, 1), (1, 1), (1, 4), (0, 4)])
    assert math.isclose(_volume(g.prism(ell, 0.0, 2.0)), ell.area * 2.0, rel_tol=1e-5)


def test_fence_is_a_thin_wall_of_its_width_and_height() -> None:
    mesh = g.wall(np.array([[0.0, 0.0], [20.0, 0.0]]), 0.1, 1.5)
    assert math.isclose(_volume(mesh), 20 * 0.1 * 1.5, rel_tol=1e-5)
    assert np.ptp(mesh.vertices[:, 1]) <= 0.1 + 1e-6


def test_polyline_segments_drop_segments_touching_nan() -> None:
    x = np.array([0.0, 1.0, np.nan, 3.0, 4.0])
    seg = g.polyline_segments(x, np.zeros(5), 0.0)
    assert seg.shape == (2, 2, 3)
    assert seg.dtype == np.float32


def test_frustums_are_eight_segments_each_pointing_along_yaw() -> None:
    seg = g.frustum_segments(
        np.array([0.0, 5.0]), np.array([0.0, 5.0]), np.array([0.0, math.pi / 2]),
        np.radians([60.0, 60.0]),
    )  # fmt: skip
    assert seg.shape == (16, 2, 3)
    # The first frame looks east: its far corners are FRUSTUM_DEPTH_M ahead in x.
    far = seg[:4, 1, :]
    assert np.allclose(far[:, 0], g.FRUSTUM_DEPTH_M, atol=1e-5)
    half = math.tan(math.radians(30)) * g.FRUSTUM_DEPTH_M
    assert np.isclose(np.abs(far[:, 1]).max(), half, atol=1e-5)
    # The second looks north from (5, 5).
    assert np.allclose(seg[8:12, 1, 1], 5.0 + g.FRUSTUM_DEPTH_M, atol=1e-5)


def test_yaw_quaternion_turns_x_onto_the_yaw_direction() -> None:
    w, _, _, z = g.yaw_wxyz(math.pi / 2)
    # Rotating (1, 0, 0) by a z-axis quaternion gives (cos, sin, 0) of twice the half angle.
    assert math.isclose(w * w - z * z, 0.0, abs_tol=1e-12)
    assert math.isclose(2 * w * z, 1.0)
