"""Put a prepared run into a viser scene: static geometry once, the robot as posable frames.

The builders take any viser ``SceneApi`` (a client's own ``client.scene`` for live replay, the
server's ``scene`` when recording a file), so the live view and the download are drawn by the
same code. Per frame only :meth:`RobotNodes.set_pose` runs: it writes positions and
quaternions of four frames, never geometry.
"""

from __future__ import annotations

import html
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from app.replay import geometry as g
from app.replay.framing import fit_overview
from app.replay.labels import (
    LABEL_FONT_SCREEN_SCALE,
    Camera,
    PlacedLabel,
    overview_label_camera,
    spread_labels,
)
from app.replay.model import LEGEND_ITEMS, ROUTE_COLOURS, ReplayRun, grid_size_m
from app.replay.pictures import JPEG_QUALITY
from app.replay.timeline import Pose

ROOT = "/run"
# The track is near-black as on the editor's map: no route colour is near it.
TRACK_COLOUR = (17, 17, 17)
ROBOT_MARKER_COLOUR = (230, 0, 200)  # magenta: in no route, item or track
FRUSTUM_COLOUR = (130, 130, 150)
FRUSTUM_HIT_COLOUR = (255, 0, 60)
PICTURE_COLOUR = (40, 40, 40)
PICTURE_DEPTH_M = 1.0  # drawn depth of a picture's frustum on a small scene
PICTURE_SCENE_FRACTION = 1.0 / 80.0  # ... and per metre of scene span, to see it overall
BODY_COLOUR = (60, 60, 70)
MODULE_COLOURS = ((230, 70, 70), (70, 180, 70), (70, 110, 230))  # modules 1, 2, 3
WHEEL_COLOUR = (25, 25, 25)
BODY_BOTTOM_M = 0.14  # body plate height above ground (above the wheels)
BODY_TOP_M = 0.19
ARROW_LENGTH_M = 2.0  # marker length on a small scene before the first camera message
ARROW_SCENE_FRACTION = 1.0 / 25.0  # ... and per metre of scene span: the overview's marker
# The marker follows the view: its length is a share of the camera's distance (a few per cent
# of the picture's height whatever the zoom), never below the robot's own size and never above
# the overview's. A fixed 80 m marker on a 2 km scene covered the view when following the robot.
MARKER_VIEW_FRACTION = 0.05  # marker length per metre of camera distance
MARKER_MIN_M = 0.6  # about the robot's width (0.46 m between wheels)
PICTURE_VIEW_FRACTION = 0.02  # a picture frustum's depth per metre of camera distance
RESIZE_STEP = 1.2  # sizes change in steps of this ratio: a zoom sends few messages
LABEL_LIFT_FRACTION = 1.0 / 40.0  # label height above its place per metre of scene span
LABEL_LIFT_VIEW_FRACTION = 1.0 / 60.0  # ... at most this per metre of camera distance
SCAN_FRUSTUM_VIEW_FRACTION = 0.02  # a scan frustum's depth per metre of camera distance


@dataclass
class StaticNodes:
    """Handles of a run's static scene nodes, by name (for tests and removal)."""

    handles: dict[str, Any] = field(default_factory=dict)

    def remove(self) -> None:
        """Remove every node from the scene."""
        for h in self.handles.values():
            h.remove()
        self.handles.clear()


@dataclass
class RobotNodes:
    """The robot: a body frame, three module frames under it, two wheels per module."""

    body_frame: Any
    body: Any
    module_frames: list[Any]
    modules: list[Any]
    wheels: list[Any]  # six, paper numbering: module 1 left, right, module 2 left, ...
    marker: Any = None  # the heading marker, drawn 1 m long and scaled to the view
    marker_length_m: float = 1.0

    def set_pose(self, pose: Pose) -> None:
        """Move the robot to a pose: only positions and quaternions are sent."""
        self.body_frame.position = (pose.x_m, pose.y_m, 0.0)
        self.body_frame.wxyz = g.yaw_wxyz(pose.yaw_rad)
        for frame, angle in zip(self.module_frames, pose.module_angles_rad, strict=True):
            frame.wxyz = g.yaw_wxyz(angle)

    def fit_view(self, camera_distance_m: float, span_m: float) -> bool:
        """Size the heading marker for a camera this far from the robot; True if it changed."""
        length = marker_length_m(camera_distance_m, span_m)
        if self.marker is None or not _step_changed(self.marker_length_m, length):
            return False
        self.marker.scale = length
        self.marker_length_m = length
        return True

    def remove(self) -> None:
        """Remove the robot from the scene (children go with the body frame)."""
        self.body_frame.remove()


def build_static(scene: Any, run: ReplayRun, panel: bool = True) -> StaticNodes:
    """Add the ground grid, obstacles, targets, routes, track, frustums and labels.

    ``panel``: the view has viser's control panel over its right side (not so in a download).
    """
    nodes = StaticNodes()
    h = nodes.handles
    width, height, (cx, cy) = grid_size_m(run)
    h["grid"] = scene.add_grid(
        f"{ROOT}/grid",
        width=width,
        height=height,
        cell_size=10.0,
        section_size=100.0,
        position=(cx, cy, 0.0),
        fade_distance=max(width, height) * 2.0,
    )
    for group in run.meshes:
        if group.mesh.empty:
            continue
        h[group.name] = scene.add_mesh_simple(
            f"{ROOT}/{group.name}",
            group.mesh.vertices,
            group.mesh.faces,
            color=group.colour,
            opacity=group.opacity,
            side="double",
            flat_shading=True,
            cast_shadow=False,  # shadows of a 2 km scene cost frames and show nothing useful
            receive_shadow=False,
        )
    for name, seg, colour in run.routes:
        if len(seg):
            h[name] = scene.add_line_segments(
                f"{ROOT}/{name}", seg, colour, thickness=2.0, thickness_units="screen"
            )
    if len(run.track):
        h["track"] = scene.add_line_segments(
            f"{ROOT}/track", run.track, TRACK_COLOUR, thickness=3.0, thickness_units="screen"
        )
    # Scan frustums are drawn at their largest (the overview's) and refit to the view.
    scale = scan_frustum_depth_m(math.inf, scene_span_m(run)) / g.FRUSTUM_DEPTH_M
    if len(run.frustums):
        h["frustums"] = scene.add_line_segments(
            f"{ROOT}/frustums/all", scaled_frustums(run.frustums, scale), FRUSTUM_COLOUR,
            thickness=1.0, thickness_units="screen",
        )  # fmt: skip
    if len(run.frustums_hit):
        h["frustums_hit"] = scene.add_line_segments(
            f"{ROOT}/frustums/identified", scaled_frustums(run.frustums_hit, scale),
            FRUSTUM_HIT_COLOUR, thickness=2.5, thickness_units="screen",
        )  # fmt: skip
    add_pictures(scene, run, h)
    # Labels float above their place like pins (anchored at their bottom edge): drawn over
    # everything, a label at its place would hide the robot whenever it stands at an event.
    # At overview distance labels of nearby places would touch: they are spread on screen.
    lift = max(0.0, scene_span_m(run) * LABEL_LIFT_FRACTION)
    show_labels(scene, nodes, placed_labels(run, lift, panel))
    return nodes


def placed_labels(run: ReplayRun, lift_m: float, panel: bool = True) -> list[PlacedLabel]:
    """Return the run's labels where the scene draws them: lifted, and apart at the overview."""
    camera = overview_label_camera(*overview_camera(run, panel), panel=panel)
    return spread_labels(run.labels, camera, lift_m)


def labels_for_view(run: ReplayRun, camera: Camera) -> list[PlacedLabel]:
    """Return the run's labels laid out for a camera the browser reported (lift to match)."""
    lift = min(
        scene_span_m(run) * LABEL_LIFT_FRACTION, camera.distance_m * LABEL_LIFT_VIEW_FRACTION
    )
    return spread_labels(run.labels, camera, max(0.0, lift))


def show_labels(scene: Any, nodes: StaticNodes, labels: list[PlacedLabel]) -> int:
    """Make the scene's labels these ones, sending only what changed; return the changes."""
    h = nodes.handles
    sent = 0
    for i, label in enumerate(labels):
        handle = h.get(f"label/{i}")
        if handle is None:
            h[f"label/{i}"] = scene.add_label(
                f"{ROOT}/labels/{i}", label.text, position=label.position_m,
                font_screen_scale=LABEL_FONT_SCREEN_SCALE, anchor=label.anchor,
                visible=label.visible,
            )  # fmt: skip
            sent += 1
            continue
        if handle.text != label.text:
            handle.text = label.text
            sent += 1
        if handle.anchor != label.anchor:
            handle.anchor = label.anchor
            sent += 1
        if tuple(float(v) for v in handle.position) != label.position_m:
            handle.position = label.position_m
            sent += 1
        if handle.visible != label.visible:
            handle.visible = label.visible
            sent += 1
    i = len(labels)
    while f"label/{i}" in h:
        h.pop(f"label/{i}").remove()
        i += 1
        sent += 1
    return sent


def add_pictures(scene: Any, run: ReplayRun, handles: dict[str, Any]) -> None:
    """Add one frustum per camera picture, at its pose, showing the picture (sent once)."""
    hfov = math.radians(run.config.camera.hfov_deg)
    depth = max(PICTURE_DEPTH_M, scene_span_m(run) * PICTURE_SCENE_FRACTION)
    for i, pic in enumerate(run.pictures):
        # viser's fov is the vertical one; the config gives the horizontal one.
        vfov = 2.0 * math.atan(math.tan(hfov / 2.0) / pic.aspect)
        handles[f"picture/{i}"] = scene.add_camera_frustum(
            f"{ROOT}/pictures/{i}", fov=vfov, aspect=pic.aspect, scale=depth,
            color=PICTURE_COLOUR, image=pic.rgb, format="jpeg", jpeg_quality=JPEG_QUALITY,
            wxyz=g.camera_wxyz(pic.yaw_rad), position=(pic.x_m, pic.y_m, g.CAMERA_HEIGHT_M),
            thickness=1.5, thickness_units="screen", cast_shadow=False, receive_shadow=False,
        )  # fmt: skip


def build_robot(scene: Any, run: ReplayRun) -> RobotNodes:
    """Add the robot to scale: triangular body, three modules, six wheels."""
    cfg = run.config
    pivots = cfg.module_pivots_m
    radius = cfg.wheel_diameter_m / 2.0
    track = cfg.module_track_m
    body_frame = scene.add_frame(f"{ROOT}/robot", show_axes=False)
    body_mesh = g.triangle_body(pivots, BODY_BOTTOM_M, BODY_TOP_M)
    body = scene.add_mesh_simple(
        f"{ROOT}/robot/body", body_mesh.vertices, body_mesh.faces, color=BODY_COLOUR,
        flat_shading=True,
    )  # fmt: skip
    frames: list[Any] = []
    modules: list[Any] = []
    wheels: list[Any] = []
    housing = g.box((radius * 1.4, track * 0.7, 0.05), (0.0, 0.0, radius + 0.02))
    wheel_width = min(0.04, track * 0.3)
    for i, (px, py) in enumerate(pivots):
        name = f"{ROOT}/robot/module_{i + 1}"
        frame = scene.add_frame(name, show_axes=False, position=(px, py, 0.0))
        frames.append(frame)
        modules.append(
            scene.add_mesh_simple(
                f"{name}/housing",
                housing.vertices,
                housing.faces,
                color=MODULE_COLOURS[i],
                flat_shading=True,
            )
        )
        for side, y in (("left", track / 2.0), ("right", -track / 2.0)):
            mesh = g.wheel(radius, wheel_width, (0.0, y, radius))
            wheels.append(
                scene.add_mesh_simple(
                    f"{name}/wheel_{side}", mesh.vertices, mesh.faces, color=WHEEL_COLOUR
                )
            )
    # A flat translucent arrow under the robot so a 0.4 m robot can be found on a 2 km map;
    # it is a child of the body frame, so it moves with the pose at no extra cost.
    length = max(ARROW_LENGTH_M, scene_span_m(run) * ARROW_SCENE_FRACTION)
    # Lifted with its size: at overview distance the depth buffer cannot tell a centimetre
    # above the ground from the ground, and the marker would flicker under the grid; high
    # enough, it is also drawn over the track and route lines it sits on.
    # Drawn 1 m long and scaled (fit_view), so a zoom changes one number, not the geometry.
    arrow = g.heading_arrow(1.0, z_m=0.1)
    marker = scene.add_mesh_simple(
        f"{ROOT}/robot/heading_marker", arrow.vertices, arrow.faces, color=ROBOT_MARKER_COLOUR,
        side="double", scale=length,
    )  # fmt: skip
    return RobotNodes(body_frame, body, frames, modules, wheels, marker, length)


def marker_length_m(camera_distance_m: float, span_m: float) -> float:
    """Return the heading marker's length, m, for a camera this far from the robot."""
    largest = max(ARROW_LENGTH_M, span_m * ARROW_SCENE_FRACTION)
    return min(largest, max(MARKER_MIN_M, camera_distance_m * MARKER_VIEW_FRACTION))


def picture_depth_m(camera_distance_m: float, span_m: float) -> float:
    """Return a picture frustum's drawn depth, m, for a camera this far from the scene."""
    largest = max(PICTURE_DEPTH_M, span_m * PICTURE_SCENE_FRACTION)
    return min(largest, max(PICTURE_DEPTH_M, camera_distance_m * PICTURE_VIEW_FRACTION))


def scan_frustum_depth_m(camera_distance_m: float, span_m: float) -> float:
    """Return a scan frustum's drawn depth, m, for a camera this far from the scene.

    As the picture frustums: 2 % of the distance, from the 1.5 m of a small scene up to an
    80th of the span (25 m on the 2 km finale, where 1.5 m was a dot from the overview).
    """
    largest = max(g.FRUSTUM_DEPTH_M, span_m * PICTURE_SCENE_FRACTION)
    low = g.FRUSTUM_DEPTH_M
    return min(largest, max(low, camera_distance_m * SCAN_FRUSTUM_VIEW_FRACTION))


def scaled_frustums(segments: g.F32, factor: float) -> g.F32:
    """Return frustum segments (8 per frame, apex first) scaled about each frame's apex."""
    blocks = segments.reshape(-1, 8, 2, 3)
    apex = blocks[:, 0:1, 0:1, :]
    out: g.F32 = (apex + (blocks - apex) * np.float32(factor)).reshape(-1, 2, 3)
    return out.astype(np.float32)


def fit_scan_frustums(
    nodes: StaticNodes, run: ReplayRun, depth_m: float, current_m: float
) -> float:
    """Redraw the scan frustums at depth ``depth_m`` if it moved a step; return the depth.

    A line set has one transform for all its frames, so its points are resent (the finale's
    246 frames are 47 kB), in steps of 1.2x as the other sizes.
    """
    if not _step_changed(current_m, depth_m):
        return current_m
    factor = depth_m / g.FRUSTUM_DEPTH_M
    for name, segments in (("frustums", run.frustums), ("frustums_hit", run.frustums_hit)):
        if name in nodes.handles:
            nodes.handles[name].points = scaled_frustums(segments, factor)
    return depth_m


def _step_changed(old: float, new: float) -> bool:
    """Whether a size moved by a resize step or more (either way)."""
    return max(old, new) > RESIZE_STEP * min(old, new)


def fit_pictures(nodes: StaticNodes, depth_m: float, current_m: float) -> float:
    """Give every picture frustum the depth ``depth_m`` if it moved a step; return the depth."""
    if not _step_changed(current_m, depth_m):
        return current_m
    for name, handle in nodes.handles.items():
        if name.startswith("picture/"):
            handle.scale = depth_m
    return depth_m


def _swatch(colour: tuple[int, int, int], text: str) -> str:
    r, g_, b = colour
    box = "display:inline-block;width:14px;height:10px;margin-right:6px;"
    box += f"background:rgb({r},{g_},{b})"
    return f'<div><span style="{box}"></span>{html.escape(text)}</div>'


def legend_html(run: ReplayRun) -> str:
    """Return the legend of a run's scene as HTML: each colour and what it stands for."""
    rows = [_swatch(TRACK_COLOUR, "track (where the robot went)")]
    rows.append(_swatch(ROBOT_MARKER_COLOUR, "robot (arrow points ahead)"))
    routes = run.mission.routes if run.mission is not None else ()
    for i, route in enumerate(routes):
        role = "primary" if i == 0 else f"backup {i}"
        colour = ROUTE_COLOURS[i % len(ROUTE_COLOURS)]
        rows.append(_swatch(colour, f"{route.name or route.id} ({role})"))
    for colour, text in LEGEND_ITEMS:
        rows.append(_swatch(colour, text))
    return '<div style="font-size:12px"><b>Legend</b>' + "".join(rows) + "</div>"


def scene_span_m(run: ReplayRun) -> float:
    """Return the larger side of the run's extent, m (at least 10)."""
    x0, y0, x1, y1 = run.extent_m
    return max(x1 - x0, y1 - y0, 10.0)


def clip_planes(run: ReplayRun) -> tuple[float, float]:
    """Return camera (near, far) clipping distances, m, that hold the whole scene.

    viser's default far plane is 1000 m: the overview camera of a 2 km mission sits beyond it
    and the tab opened white. Far covers the overview distance several times over (zooming
    out); near grows with it so depth precision stays enough for flat items 5 mm apart.
    """
    far = max(1000.0, scene_span_m(run) * 6.0)
    return max(0.01, far / 200_000.0), far


def overview_camera(
    run: ReplayRun, panel: bool = True
) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """Return a camera (position, look-at) that shows the whole run from the south, above,
    in the part of the tab left of the control panel (app.replay.framing)."""
    return fit_overview(run.extent_m, scene_span_m(run), panel=panel)
