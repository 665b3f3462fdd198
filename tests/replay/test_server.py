"""The live replay: per-client scenes on one viser server, driven through real websockets."""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np
import pytest

from app.replay.geometry import yaw_wxyz
from app.replay.headless import HeadlessClient
from app.replay.server import ReplayServer, run_id_from_path
from weed_core.runlog.data import RunData


def _ws(server: ReplayServer, path: str = "") -> str:
    return f"ws://127.0.0.1:{server.port}{path}"


def _eventually(check: Callable[[], bool], timeout_s: float = 5.0) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if check():
            return
        time.sleep(0.02)
    raise AssertionError("condition not met in time")


def test_server_binds_loopback_and_reports_the_real_port(server: ReplayServer) -> None:
    assert server.viser.get_host() == "127.0.0.1"
    assert server.port > 0  # asked for 0: the OS chose, and we read it back
    assert server.url_for("r 1").startswith(f"http://127.0.0.1:{server.port}/?websocket=ws://")
    assert server.url_for("r 1").endswith("/run/r%201")


def test_run_id_is_read_from_the_websocket_path() -> None:
    assert run_id_from_path("/run/abc") == "abc"
    assert run_id_from_path("/run/r%201/") == "r 1"
    assert run_id_from_path("/") is None
    assert run_id_from_path(None) is None


def test_scene_holds_robot_track_and_frustums_for_a_known_run(
    server: ReplayServer, square_run: RunData
) -> None:
    path = server.open("square", square_run)
    client = HeadlessClient(_ws(server, path))
    try:
        (view,) = server.wait_for_clients(1)
        assert view.run is not None and view.run.run_id == "square"
        scene = view.client.scene
        # The robot: a body, three modules, six wheels, as nodes viser's server holds.
        for name in ("/run/robot", "/run/robot/body"):
            assert scene.get_handle_by_name(name) is not None, name
        for i in (1, 2, 3):
            assert scene.get_handle_by_name(f"/run/robot/module_{i}/housing") is not None
            for side in ("left", "right"):
                assert scene.get_handle_by_name(f"/run/robot/module_{i}/wheel_{side}") is not None
        assert view.robot is not None
        assert len(view.robot.module_frames) == 3 and len(view.robot.wheels) == 6
        # Track and frustums are batched: one node each, holding every segment.
        static = view.static
        assert static is not None
        track = scene.get_handle_by_name("/run/track")
        assert track is not None
        assert np.asarray(static.handles["track"].points).shape == (len(square_run.t_s) - 1, 2, 3)
        frames = len(square_run.frame_t_s)
        assert np.asarray(static.handles["frustums"].points).shape == (8 * frames, 2, 3)
        hits = sum(1 for t in square_run.frame_targets if t)
        assert hits > 0
        assert np.asarray(static.handles["frustums_hit"].points).shape == (8 * hits, 2, 3)
        # Known and world-only obstacles, routes, targets and event labels are in the scene.
        for name in ("obstacles/known_building", "obstacles/known_wall", "obstacles/world"):
            assert name in static.handles
        assert "routes/0_primary" in static.handles and "routes/1_backup" in static.handles
        texts = [h.text for k, h in static.handles.items() if k.startswith("label/")]
        assert any(t.startswith("world only: fence") for t in texts)
        assert any("target identified" in t for t in texts)
        assert len(static.handles) < 400  # batched: hundreds of nodes, not thousands
    finally:
        client.close()


def test_scrubbing_moves_the_robot_to_the_logged_pose(
    server: ReplayServer, square_run: RunData
) -> None:
    client = HeadlessClient(_ws(server, server.open("square", square_run)))
    try:
        (view,) = server.wait_for_clients(1)
        assert view.robot is not None
        for i in (0, 333, 777, 1150):
            view.seek(float(square_run.t_s[i] - square_run.t_s[0]))
            body = view.robot.body_frame
            assert tuple(body.position) == pytest.approx(
                (square_run.x_m[i], square_run.y_m[i], 0.0), abs=1e-6
            )
            assert _same_rotation(body.wxyz, yaw_wxyz(float(square_run.yaw_rad[i])))
            for frame, angle in zip(
                view.robot.module_frames, square_run.module_angles_rad[i], strict=True
            ):
                assert _same_rotation(frame.wxyz, yaw_wxyz(float(angle)))
    finally:
        client.close()


def test_scrubbing_sends_poses_only_never_geometry(
    server: ReplayServer, square_run: RunData
) -> None:
    client = HeadlessClient(_ws(server, server.open("square", square_run)))
    try:
        (view,) = server.wait_for_clients(1)
        _eventually(lambda: client.saw("/run/track") and client.saw("/run/frustums/all"))
        time.sleep(0.3)
        geometry = ("MeshMessage", "LineSegmentsMessage", "LabelMessage", "GridMessage")
        before = {t: client.types[t] for t in geometry}
        poses_before = client.types["SetOrientationMessage"] + client.types["SetPositionMessage"]
        for t in np.linspace(0.0, 110.0, 60):
            view.seek(float(t))
            server.flush()
            time.sleep(0.01)

        def poses() -> int:
            return client.types["SetOrientationMessage"] + client.types["SetPositionMessage"]

        # viser coalesces a node's updates within a send window, so fewer arrive than are sent.
        _eventually(lambda: poses() > poses_before + 5)
        time.sleep(0.3)
        assert {t: client.types[t] for t in geometry} == before
    finally:
        client.close()


def test_dragging_the_slider_in_the_browser_scrubs(
    server: ReplayServer, square_run: RunData
) -> None:
    client = HeadlessClient(_ws(server, server.open("square", square_run)))
    try:
        (view,) = server.wait_for_clients(1)
        client.set_gui_value(view.gui_time, 42.0)
        _eventually(lambda: view.t_s == pytest.approx(42.0))
        i = int(np.searchsorted(square_run.t_s, 42.0))
        assert view.robot is not None
        assert view.robot.body_frame.position[0] == pytest.approx(square_run.x_m[i], abs=1e-6)
    finally:
        client.close()


def test_two_clients_with_two_runs_are_independent(
    server: ReplayServer, square_run: RunData, small_run: RunData
) -> None:
    server.open("square", square_run)
    server.open("small", small_run)
    c1 = HeadlessClient(_ws(server, "/run/square"))
    c2 = HeadlessClient(_ws(server, "/run/small"))
    try:
        v1, v2 = server.wait_for_clients(2)
        assert v1.run is not None and v2.run is not None
        assert {v1.run.run_id, v2.run.run_id} == {"square", "small"}
        assert v1.robot is not None and v2.robot is not None
        before = tuple(v2.robot.body_frame.position)
        v1.seek(70.0)
        assert tuple(v2.robot.body_frame.position) == before
        assert v2.t_s == 0.0 and v1.t_s == 70.0
        # Playing one tab advances only that tab's clock.
        v2.set_speed(50.0)
        v2.play()
        _eventually(lambda: v2.t_s > 5.0)
        assert v1.t_s == 70.0 and not v1.playing
        v2.pause()
        # Each tab's slider and scene are its own (per-client GUI and scene).
        assert v1.gui_time.max != v2.gui_time.max
        assert v1.client.scene is not v2.client.scene
    finally:
        c1.close()
        c2.close()


def test_event_buttons_and_follow_camera(server: ReplayServer, square_run: RunData) -> None:
    client = HeadlessClient(_ws(server, server.open("square", square_run)))
    try:
        (view,) = server.wait_for_clients(1)
        assert view.run is not None
        first = view.next_event()
        assert first is not None and first in view.run.event_times_s
        second = view.next_event()
        assert second is not None and second > first
        assert view.previous_event() == first
        view.set_follow(True)
        view.seek(20.0)
        assert view.pose is not None
        assert tuple(view.client.camera.look_at)[:2] == pytest.approx(
            (view.pose.x_m, view.pose.y_m), abs=1e-6
        )
    finally:
        client.close()


def test_unknown_run_falls_back_to_the_latest_and_dropdown_lists_all(
    server: ReplayServer, square_run: RunData, small_run: RunData
) -> None:
    server.open("square", square_run)
    server.open("small", small_run)
    client = HeadlessClient(_ws(server, "/run/nope"))
    try:
        (view,) = server.wait_for_clients(1)
        assert view.run is not None and view.run.run_id == "small"
        assert set(view.gui_run.options) == {
            "square: demo square · completed",
            "small: demo square · completed",
        }
        client.set_gui_value(view.gui_run, "square: demo square · completed")
        _eventually(lambda: view.run is not None and view.run.run_id == "square")
        server.close("square")
        assert view.run is None and view.gui_run.options == ("small: demo square · completed",)
    finally:
        client.close()


def _same_rotation(q1: object, q2: tuple[float, float, float, float]) -> bool:
    a = np.asarray(q1, dtype=np.float64)
    b = np.asarray(q2, dtype=np.float64)
    return bool(math.isclose(abs(float(a @ b)), 1.0, abs_tol=1e-6))


def test_robot_log_without_mission_or_module_angles_still_replays(
    server: ReplayServer, small_run: RunData
) -> None:
    import dataclasses

    bare = dataclasses.replace(
        small_run,
        info=dataclasses.replace(small_run.info, mission=None, robot_config=None),
        module_angles_rad=np.full_like(small_run.module_angles_rad, np.nan),
    )
    client = HeadlessClient(_ws(server, server.open("gps-only", bare)))
    try:
        (view,) = server.wait_for_clients(1)
        assert view.static is not None and view.robot is not None
        assert "track" in view.static.handles
        assert not any(k.startswith("obstacles/") for k in view.static.handles)
        pose = view.seek(10.0)
        assert pose is not None and pose.module_angles_rad == (0.0, 0.0, 0.0)
    finally:
        client.close()


def test_start_replay_server_follows_the_app_settings() -> None:
    from types import SimpleNamespace

    from app.replay.service import start_replay_server

    srv = start_replay_server(SimpleNamespace(host="127.0.0.1", replay_port=0))
    try:
        assert srv.viser.get_host() == "127.0.0.1"
        assert srv.port not in (0, 8080, 8081)  # asked for an ephemeral port, and got one
    finally:
        srv.stop()
