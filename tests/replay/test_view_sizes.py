"""On a 2 km scene the robot's marker and the picture frustums follow the view: readable from
the overview, and no bigger than a few per cent of the picture when the camera is close (the
fixed 80 m marker covered the view when following the robot)."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
import pytest
from viser import _messages

from app.replay.demo import demo_run
from app.replay.headless import HeadlessClient
from app.replay.scene import scene_span_m
from app.replay.server import ReplayServer


def _eventually(check: Callable[[], bool], timeout_s: float = 10.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not check():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.02)


def _camera(
    client: HeadlessClient, position: tuple[float, ...], look_at: tuple[float, ...]
) -> None:
    client.send(
        _messages.ViewerCameraMessage(
            wxyz=(1.0, 0.0, 0.0, 0.0),
            position=position,
            fov=0.9,
            near=0.05,
            far=20000.0,
            image_height=720,
            image_width=1280,
            look_at=look_at,
            up_direction=(0.0, 0.0, 1.0),
        )
    )


def test_marker_is_readable_from_overview_and_small_when_close(server: ReplayServer) -> None:
    run = demo_run(60.0, side_m=2000.0, speed_mps=30.0)
    client = HeadlessClient(f"ws://127.0.0.1:{server.port}{server.open('big', run)}")
    try:
        (view,) = server.wait_for_clients(1)
        assert view.run is not None and view.robot is not None
        assert scene_span_m(view.run) > 1900
        pose = view.seek(10.0)
        assert pose is not None
        robot = np.array([pose.x_m, pose.y_m, 0.0])
        # From the overview (1.7 km away) the marker is tens of metres long: a few pixels.
        far = tuple(robot + np.array([0.0, -1100.0, 1300.0]))
        _camera(client, far, tuple(robot))
        _eventually(lambda: view.robot is not None and view.robot.marker_length_m > 40.0)
        # Following from 3 m (and zoomed out to 14 m) it is robot-sized, not 80 m.
        view.set_follow(True)
        view.seek(12.0)
        assert view.robot.marker_length_m < 1.0
        pose = view.pose
        assert pose is not None
        robot = np.array([pose.x_m, pose.y_m, 0.0])
        near = robot + np.array([-9.0, -9.0, 5.0])
        _camera(client, tuple(near), tuple(robot))
        _eventually(lambda: np.allclose(view.client.camera.position, near))
        view.fit_view()
        distance = float(np.linalg.norm([9.0, 9.0, 5.0]))
        assert view.robot.marker_length_m <= 0.1 * distance
        assert view.robot.marker.scale == view.robot.marker_length_m
    finally:
        client.close()


def _frustum_depth(points: np.ndarray) -> float:
    """The drawn depth of the first scan frustum: apex to the middle of its far rectangle."""
    block = np.asarray(points, float).reshape(-1, 8, 2, 3)[0]
    apex, corners = block[0, 0], block[:4, 1]
    return float(np.linalg.norm(corners.mean(axis=0) - apex))


def test_scan_frustums_are_readable_from_overview_and_small_when_close(
    server: ReplayServer,
) -> None:
    run = demo_run(60.0, side_m=2000.0, speed_mps=30.0)
    client = HeadlessClient(f"ws://127.0.0.1:{server.port}{server.open('big', run)}")
    try:
        (view,) = server.wait_for_clients(1)
        assert view.run is not None and view.static is not None
        handle = view.static.handles["frustums"]
        assert len(view.run.frustums) > 0
        # Built at the overview's size: an 80th of the 2 km span, not 1.5 m.
        overview_depth = _frustum_depth(handle.points)
        assert overview_depth > 20.0
        # The camera comes to 10 m from the scene: the frustums shrink to their 1.5 m.
        look = np.asarray(view.run.frustums[0, 0], float)
        _camera(client, tuple(look + np.array([0.0, -6.0, 8.0])), tuple(look))
        _eventually(lambda: _frustum_depth(handle.points) < 2.0)
        assert _frustum_depth(handle.points) == pytest.approx(1.5, rel=0.05)
        # The apexes stay where the camera was: scaling is about each frame's own camera.
        np.testing.assert_allclose(
            np.asarray(handle.points).reshape(-1, 8, 2, 3)[:, 0, 0],
            view.run.frustums.reshape(-1, 8, 2, 3)[:, 0, 0],
            atol=1e-3,
        )
        # Zoomed out again, they grow back (in steps, not per message).
        _camera(client, tuple(look + np.array([0.0, -1100.0, 1300.0])), tuple(look))
        _eventually(lambda: _frustum_depth(handle.points) > 20.0)
    finally:
        client.close()
