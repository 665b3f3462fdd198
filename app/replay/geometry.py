"""Build the replay's geometry as plain numpy arrays: robot parts, obstacles, lines, frustums.

Everything here is pure: arrays in, arrays out, in the local ENU frame of the mission (metres,
x east, y north, z up). Line sets are ``(N, 2, 3)`` float32 segment arrays so that thousands of
track points or camera frustums go to the browser as one scene node each.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import shapely
from shapely.geometry import LineString, Polygon
from shapely.geometry.polygon import orient

F32 = npt.NDArray[np.float32]
F64 = npt.NDArray[np.float64]
U32 = npt.NDArray[np.uint32]

CAMERA_HEIGHT_M = 0.35  # camera above the ground, for drawing frustums
FRUSTUM_DEPTH_M = 1.5  # drawn depth of a frustum (the identify range would swamp the view)
FRUSTUM_ASPECT = 4.0 / 3.0


@dataclass(frozen=True)
class Mesh:
    """A triangle mesh: vertices (V, 3) float32 metres, faces (F, 3) uint32."""

    vertices: F32
    faces: U32

    @staticmethod
    def merge(meshes: list[Mesh]) -> Mesh:
        """Concatenate meshes into one (empty input gives an empty mesh)."""
        if not meshes:
            return Mesh(np.zeros((0, 3), np.float32), np.zeros((0, 3), np.uint32))
        offsets = np.cumsum([0] + [len(m.vertices) for m in meshes[:-1]])
        verts = np.concatenate([m.vertices for m in meshes]).astype(np.float32)
        faces = np.concatenate([m.faces + off for m, off in zip(meshes, offsets, strict=True)])
        return Mesh(verts, faces.astype(np.uint32))

    @property
    def empty(self) -> bool:
        """Whether the mesh has no triangles."""
        return len(self.faces) == 0


def yaw_wxyz(yaw_rad: float) -> tuple[float, float, float, float]:
    """Return the unit quaternion (w, x, y, z) of a rotation by yaw about +z."""
    return (math.cos(yaw_rad / 2.0), 0.0, 0.0, math.sin(yaw_rad / 2.0))


def camera_wxyz(yaw_rad: float) -> tuple[float, float, float, float]:
    """Return the quaternion (w, x, y, z) of a camera on a body at yaw, looking along body +x.

    viser's frustum is an OpenCV camera (+z ahead, +x right, +y down): its +z goes to the
    body's +x, +x to the body's -y (right) and +y to -z (down), then the body turns by yaw.
    """
    # the camera-to-body rotation as a quaternion: (w, x, y, z) = (1/2, -1/2, 1/2, -1/2)
    cam = (0.5, -0.5, 0.5, -0.5)
    yw, yz = math.cos(yaw_rad / 2.0), math.sin(yaw_rad / 2.0)
    w, x, y, z = cam
    # yaw (about +z) times cam: (yw + yz k)(w + x i + y j + z k)
    return (yw * w - yz * z, yw * x - yz * y, yw * y + yz * x, yw * z + yz * w)


def prism(polygon: Polygon, z0_m: float, z1_m: float) -> Mesh:
    """Extrude a polygon (holes allowed) from z0 to z1: top cap, bottom cap and side walls."""
    if polygon.is_empty or polygon.area <= 0:
        return Mesh.merge([])
    # Exterior counter-clockwise, holes clockwise: then every side quad below faces outwards.
    polygon = orient(polygon, 1.0)
    tris = shapely.constrained_delaunay_triangles(polygon)
    cap: list[list[tuple[float, float]]] = [
        list(t.exterior.coords)[:3] for t in shapely.get_parts(tris) if t.area > 0
    ]
    verts: list[tuple[float, float, float]] = []
    faces: list[tuple[int, int, int]] = []
    for tri in cap:
        a, b, c = tri
        # Orient each cap triangle counter-clockwise seen from above so the top faces up.
        if (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]) < 0:
            b, c = c, b
        i = len(verts)
        verts += [(a[0], a[1], z1_m), (b[0], b[1], z1_m), (c[0], c[1], z1_m)]
        faces.append((i, i + 1, i + 2))
        verts += [(a[0], a[1], z0_m), (b[0], b[1], z0_m), (c[0], c[1], z0_m)]
        faces.append((i + 3, i + 5, i + 4))
    rings = [polygon.exterior, *polygon.interiors]
    for ring in rings:
        pts = list(ring.coords)
        for (x0, y0), (x1, y1) in itertools.pairwise(pts):
            i = len(verts)
            verts += [(x0, y0, z0_m), (x1, y1, z0_m), (x1, y1, z1_m), (x0, y0, z1_m)]
            faces += [(i, i + 1, i + 2), (i, i + 2, i + 3)]
    return Mesh(np.asarray(verts, np.float32), np.asarray(faces, np.uint32))


def wall(points_xy: F64, width_m: float, height_m: float) -> Mesh:
    """Build a thin wall (fence, wall) of the given width along a polyline."""
    line = LineString([tuple(p) for p in points_xy])
    body = line.buffer(width_m / 2.0, cap_style="flat", join_style="mitre")
    if isinstance(body, Polygon):
        return prism(body, 0.0, height_m)
    return Mesh.merge([prism(p, 0.0, height_m) for p in shapely.get_parts(body)])


def box(size_xyz_m: tuple[float, float, float], center_m: tuple[float, float, float]) -> Mesh:
    """Build an axis-aligned box of the given size centred on a point."""
    sx, sy, sz = (s / 2.0 for s in size_xyz_m)
    cx, cy, cz = center_m
    corners = np.array(
        [
            [cx + dx * sx, cy + dy * sy, cz + dz * sz]
            for dz in (-1, 1)
            for dy in (-1, 1)
            for dx in (-1, 1)
        ],
        np.float32,
    )
    faces = np.array(
        [
            [0, 2, 1], [1, 2, 3],  # bottom
            [4, 5, 6], [5, 7, 6],  # top
            [0, 1, 4], [1, 5, 4],  # -y
            [2, 6, 3], [3, 6, 7],  # +y
            [0, 4, 2], [2, 4, 6],  # -x
            [1, 3, 5], [3, 7, 5],  # +x
        ],
        np.uint32,
    )  # fmt: skip
    return Mesh(corners, faces)


def wheel(radius_m: float, width_m: float, center_m: tuple[float, float, float]) -> Mesh:
    """Build a wheel: a cylinder whose axle lies along +y, centred on a point."""
    n = 16
    a = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
    cx, cy, cz = center_m
    ring_x = cx + radius_m * np.cos(a)
    ring_z = cz + radius_m * np.sin(a)
    left = np.stack([ring_x, np.full(n, cy + width_m / 2), ring_z], axis=1)
    right = np.stack([ring_x, np.full(n, cy - width_m / 2), ring_z], axis=1)
    verts = np.concatenate([left, right, [[cx, cy + width_m / 2, cz], [cx, cy - width_m / 2, cz]]])
    faces: list[tuple[int, int, int]] = []
    for i in range(n):
        j = (i + 1) % n
        faces += [(i, j, n + j), (i, n + j, n + i)]
        faces += [(2 * n, j, i), (2 * n + 1, n + i, n + j)]
    return Mesh(verts.astype(np.float32), np.asarray(faces, np.uint32))


def triangle_body(pivots_m: tuple[tuple[float, float], ...], z0_m: float, z1_m: float) -> Mesh:
    """Build the robot's triangular body plate through the module pivots."""
    return prism(Polygon(pivots_m), z0_m, z1_m)


def heading_arrow(length_m: float, z_m: float = 0.01) -> Mesh:
    """Build a flat arrow on the ground pointing along +x, centred on the origin."""
    half = length_m / 2.0
    pts = [(half, 0.0), (-half, length_m * 0.35), (-half * 0.5, 0.0), (-half, -length_m * 0.35)]
    return prism(Polygon(pts), z_m, z_m + 0.005)


def polyline_segments(x_m: F64, y_m: F64, z_m: float) -> F32:
    """Turn a polyline into (N-1, 2, 3) segments, dropping any segment with a NaN end."""
    if len(x_m) < 2:
        return np.zeros((0, 2, 3), np.float32)
    p = np.stack([x_m, y_m, np.full(len(x_m), z_m)], axis=1)
    seg = np.stack([p[:-1], p[1:]], axis=1)
    keep = np.isfinite(seg).all(axis=(1, 2))
    out: F32 = seg[keep].astype(np.float32)
    return out


def dashed_segments(x_m: F64, y_m: F64, z_m: float, dash_m: float, gap_m: float) -> F32:
    """Cut a polyline into dashes of ``dash_m`` with gaps of ``gap_m``: (N, 2, 3) segments.

    The pattern runs on across corners, as a dashed line on the map does; viser's line
    segments have no dash style of their own.
    """
    pts = np.stack([x_m, y_m], axis=1)
    out: list[tuple[tuple[float, float, float], tuple[float, float, float]]] = []
    period = dash_m + gap_m
    phase = 0.0  # distance along the pattern where the current piece starts
    for a, b in itertools.pairwise(pts):
        length = float(np.hypot(*(b - a)))
        if not (length > 0.0 and np.isfinite(length)):
            continue
        u = (b - a) / length
        s = 0.0
        while s < length:
            in_dash = phase < dash_m
            step = min(length - s, (dash_m - phase) if in_dash else (period - phase))
            if in_dash:
                p, q = a + u * s, a + u * (s + step)
                out.append(((p[0], p[1], z_m), (q[0], q[1], z_m)))
            s += step
            phase = (phase + step) % period
    if not out:
        return np.zeros((0, 2, 3), np.float32)
    return np.asarray(out, np.float32)


def frustum_segments(x_m: F64, y_m: F64, yaw_rad: F64, hfov_rad: F64) -> F32:
    """Draw each camera frame as a pyramid of 8 segments: (8 C, 2, 3) float32.

    The camera looks along the body's +x (yaw); apex at the camera, the far rectangle at
    :data:`FRUSTUM_DEPTH_M`.
    """
    c = len(x_m)
    if c == 0:
        return np.zeros((0, 2, 3), np.float32)
    half_w = np.tan(hfov_rad / 2.0) * FRUSTUM_DEPTH_M
    half_h = half_w / FRUSTUM_ASPECT
    # Far corners in the camera's body frame (forward, left, up), order around the rectangle.
    signs = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]], np.float64)
    left = signs[None, :, 0] * half_w[:, None]
    up = signs[None, :, 1] * half_h[:, None]
    cos_y, sin_y = np.cos(yaw_rad)[:, None], np.sin(yaw_rad)[:, None]
    cx = x_m[:, None] + FRUSTUM_DEPTH_M * cos_y - left * sin_y
    cy = y_m[:, None] + FRUSTUM_DEPTH_M * sin_y + left * cos_y
    cz = CAMERA_HEIGHT_M + up
    corners = np.stack([cx, cy, cz], axis=2)  # (C, 4, 3)
    apex = np.stack([x_m, y_m, np.full(c, CAMERA_HEIGHT_M)], axis=1)[:, None, :]
    rays = np.stack([np.broadcast_to(apex, corners.shape), corners], axis=2)  # (C, 4, 2, 3)
    rim = np.stack([corners, np.roll(corners, -1, axis=1)], axis=2)  # (C, 4, 2, 3)
    seg: F32 = np.concatenate([rays, rim], axis=1).reshape(-1, 2, 3).astype(np.float32)
    return seg
