"""Put a prepared run into a viser scene: static geometry once, the robot as posable frames.

The builders take any viser ``SceneApi`` (a client's own ``client.scene`` for live replay, the
server's ``scene`` when recording a file), so the live view and the download are drawn by the
same code. Per frame only :meth:`RobotNodes.set_pose` runs: it writes positions and
quaternions of four frames, never geometry.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from app.replay import geometry as g
from app.replay.model import ReplayRun, grid_size_m
from app.replay.timeline import Pose

ROOT = "/run"
TRACK_COLOUR = (255, 120, 0)
FRUSTUM_COLOUR = (130, 130, 150)
FRUSTUM_HIT_COLOUR = (255, 0, 60)
BODY_COLOUR = (60, 60, 70)
MODULE_COLOURS = ((230, 70, 70), (70, 180, 70), (70, 110, 230))  # modules 1, 2, 3
WHEEL_COLOUR = (25, 25, 25)
BODY_BOTTOM_M = 0.14  # body plate height above ground (above the wheels)
BODY_TOP_M = 0.19
ARROW_LENGTH_M = 2.0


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

    def set_pose(self, pose: Pose) -> None:
        """Move the robot to a pose: only positions and quaternions are sent."""
        self.body_frame.position = (pose.x_m, pose.y_m, 0.0)
        self.body_frame.wxyz = g.yaw_wxyz(pose.yaw_rad)
        for frame, angle in zip(self.module_frames, pose.module_angles_rad, strict=True):
            frame.wxyz = g.yaw_wxyz(angle)

    def remove(self) -> None:
        """Remove the robot from the scene (children go with the body frame)."""
        self.body_frame.remove()


def build_static(scene: Any, run: ReplayRun) -> StaticNodes:
    """Add the ground grid, obstacles, targets, routes, track, frustums and labels."""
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
    if len(run.frustums):
        h["frustums"] = scene.add_line_segments(
            f"{ROOT}/frustums/all", run.frustums, FRUSTUM_COLOUR, thickness=1.0,
            thickness_units="screen",
        )  # fmt: skip
    if len(run.frustums_hit):
        h["frustums_hit"] = scene.add_line_segments(
            f"{ROOT}/frustums/identified", run.frustums_hit, FRUSTUM_HIT_COLOUR, thickness=2.5,
            thickness_units="screen",
        )  # fmt: skip
    for i, label in enumerate(run.labels):
        h[f"label/{i}"] = scene.add_label(
            f"{ROOT}/labels/{i}", label.text, position=label.position_m, font_screen_scale=0.7
        )
    return nodes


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
    arrow = g.heading_arrow(ARROW_LENGTH_M)
    scene.add_mesh_simple(
        f"{ROOT}/robot/heading_marker", arrow.vertices, arrow.faces, color=(255, 60, 0),
        opacity=0.45, side="double",
    )  # fmt: skip
    return RobotNodes(body_frame, body, frames, modules, wheels)


def overview_camera(
    run: ReplayRun,
) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """Return a camera (position, look-at) that shows the whole run from the south, above."""
    x0, y0, x1, y1 = run.extent_m
    cx, cy = (x0 + x1) / 2.0, (y0 + y1) / 2.0
    span = max(x1 - x0, y1 - y0, 10.0)
    dist = span * 0.9
    pos = (cx, cy - dist * math.cos(math.radians(50)), dist * math.sin(math.radians(50)))
    return pos, (cx, cy, 0.0)
