"""One browser tab's replay: its own scene, GUI and clock on a shared viser server.

Everything lives in ``client.scene`` and ``client.gui``, so two people replaying two runs (or
the same run at different times) never see each other's robot, slider or camera. The methods
(:meth:`ClientView.select`, :meth:`seek`, :meth:`play`, ...) are the server-side API the GUI
callbacks, the play clock and the tests drive.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from typing import Any

import numpy as np

from app.replay.labels import OVERVIEW_VFOV_DEG, Camera
from app.replay.model import ReplayRun
from app.replay.scene import (
    RobotNodes,
    StaticNodes,
    build_robot,
    build_static,
    clip_planes,
    fit_pictures,
    fit_scan_frustums,
    labels_for_view,
    legend_html,
    overview_camera,
    picture_depth_m,
    scan_frustum_depth_m,
    scene_span_m,
    show_labels,
)
from app.replay.timeline import (
    SPEEDS,
    Pose,
    next_event_time,
    parse_speed,
    pose_at,
    previous_event_time,
    speed_label,
)

NO_RUN = "(no run loaded)"
FOLLOW_OFFSET_M = (-2.0, -2.0, 1.6)  # camera offset from the robot when follow starts
FOLLOW_MAX_DISTANCE_M = 15.0


LABEL_RELAYOUT_RATIO = 0.01  # relay the labels when the camera moved 1 % of its distance


def _moved(old: Camera, new: Camera) -> bool:
    """Whether the view changed enough to move labels on screen by about a pixel or more."""
    if old.size_px != new.size_px or abs(old.vfov_rad - new.vfov_rad) > 1e-4:
        return True
    tol = LABEL_RELAYOUT_RATIO * new.distance_m
    step = max(
        float(np.linalg.norm(np.subtract(old.position, new.position))),
        float(np.linalg.norm(np.subtract(old.look_at, new.look_at))),
    )
    return step > tol


class ClientView:
    """A client's replay state, scene nodes and timeline controls."""

    def __init__(
        self,
        client: Any,
        runs: Callable[[], dict[str, ReplayRun]],
        run: ReplayRun | None,
        start_s: float = 0.0,
    ) -> None:
        self.client = client
        self._runs = runs
        self._lock = threading.RLock()
        self.run: ReplayRun | None = None
        self.static: StaticNodes | None = None
        self.robot: RobotNodes | None = None
        self.t_s = 0.0
        self.playing = False
        self.speed = 1.0
        self.follow = False
        self.pose: Pose | None = None
        self.picture_depth_m = 0.0
        self.scan_frustum_depth_m = 0.0
        self.label_camera: Camera | None = None  # the camera the labels were last laid out for
        self._build_gui()
        # Sizes that follow the view (the robot's marker, picture frustums) are refit whenever
        # the browser reports its camera.
        client.camera.on_update(lambda _cam: self.fit_view())
        if run is not None:
            self.select(run, start_s)

    # --- GUI ---------------------------------------------------------------------------------

    def _build_gui(self) -> None:
        gui = self.client.gui
        options = self._run_options()
        self.gui_run = gui.add_dropdown("Run", options, initial_value=options[0])
        self.gui_status = gui.add_markdown("")
        self.gui_time = gui.add_slider("Time (s)", min=0.0, max=1.0, step=0.1, initial_value=0.0)
        self.gui_transport = gui.add_button_group("Playback", ("Play", "Pause"))
        self.gui_speed = gui.add_dropdown(
            "Speed", tuple(speed_label(s) for s in SPEEDS), initial_value=speed_label(1.0)
        )
        self.gui_events = gui.add_button_group("Event", ("Previous", "Next"))
        self.gui_follow = gui.add_checkbox("Follow robot", initial_value=False)
        self.gui_legend = gui.add_html("")

        self.gui_run.on_update(self._on_run)
        self.gui_time.on_update(self._on_time)
        self.gui_transport.on_click(self._on_transport)
        self.gui_speed.on_update(lambda _: self.set_speed(parse_speed(self.gui_speed.value)))
        self.gui_events.on_click(self._on_event_button)
        self.gui_follow.on_update(lambda _: self.set_follow(bool(self.gui_follow.value)))

    def _on_run(self, event: Any) -> None:
        if event.client is None:  # our own write after select()
            return
        run = self._runs().get(self._id_from_option(self.gui_run.value))
        if run is not None:
            self.select(run)

    def _on_time(self, event: Any) -> None:
        if event.client is not None:  # the user dragged it; our own writes come as None
            self.seek(float(self.gui_time.value))

    def _on_transport(self, event: Any) -> None:
        if self.gui_transport.value == "Play":
            self.play()
        else:
            self.pause()

    def _on_event_button(self, event: Any) -> None:
        if self.gui_events.value == "Next":
            self.next_event()
        else:
            self.previous_event()

    def _run_options(self) -> tuple[str, ...]:
        runs = self._runs()
        return tuple(f"{r.run_id}: {r.title}" for r in runs.values()) or (NO_RUN,)

    @staticmethod
    def _id_from_option(option: str) -> str:
        return option.split(": ", 1)[0]

    def refresh_runs(self) -> None:
        """Update the run dropdown after runs were opened or closed."""
        with self._lock:
            options = self._run_options()
            current = self.gui_run.value
            self.gui_run.options = options
            if current in options:
                self.gui_run.value = current
            if self.run is not None and self.run.run_id not in self._runs():
                self._clear()

    # --- server-side API ---------------------------------------------------------------------

    def select(self, run: ReplayRun, start_s: float = 0.0) -> None:
        """Show a run in this client only: rebuild its scene, set its clock to start_s."""
        with self._lock:
            self._clear()
            self.run = run
            with self.client.atomic():
                self.client.scene.set_up_direction("+z")
                self.static = build_static(self.client.scene, run)
                self.picture_depth_m = picture_depth_m(math.inf, scene_span_m(run))  # as built
                self.scan_frustum_depth_m = scan_frustum_depth_m(math.inf, scene_span_m(run))
                self.label_camera = None
                self.robot = build_robot(self.client.scene, run)
                self.gui_time.max = max(run.duration_s, 0.1)
                self.gui_run.value = f"{run.run_id}: {run.title}"
                self.gui_legend.content = legend_html(run)
                pos, look = overview_camera(run)
                self.client.camera.near, self.client.camera.far = clip_planes(run)
                # The field of view the labels were spread for (app.replay.labels).
                self.client.camera.fov = math.radians(OVERVIEW_VFOV_DEG)
                self.client.camera.position = pos
                self.client.camera.look_at = look
            self.seek(start_s)

    def fit_view(self) -> None:
        """Fit the marker, the frustums and the labels' layout to the camera as it is now."""
        with self._lock:
            run, robot, static, pose = self.run, self.robot, self.static, self.pose
            if run is None or robot is None or static is None:
                return
            cam = self.client.camera
            try:
                position = np.asarray(cam.position, dtype=float)
                look_at = np.asarray(cam.look_at, dtype=float)
            except AssertionError:  # no camera message from the browser yet
                return
            span = scene_span_m(run)
            here = np.array([pose.x_m, pose.y_m, 0.0]) if pose is not None else look_at
            with self.client.atomic():
                robot.fit_view(float(np.linalg.norm(position - here)), span)
                distance = float(np.linalg.norm(position - look_at))
                depth = picture_depth_m(distance, span)
                self.picture_depth_m = fit_pictures(static, depth, self.picture_depth_m)
                depth = scan_frustum_depth_m(distance, span)
                self.scan_frustum_depth_m = fit_scan_frustums(
                    static, run, depth, self.scan_frustum_depth_m
                )
                self._fit_labels(run, static, position, look_at)

    def _fit_labels(
        self, run: ReplayRun, static: StaticNodes, position: np.ndarray, look_at: np.ndarray
    ) -> None:
        """Lay the labels out again for the browser's camera once it moved noticeably.

        Labels keep their pixel size: zoomed out, places come closer on screen than their
        labels are wide, so the layout of the opening view would overlap.
        """
        cam = self.client.camera
        size = (int(cam.image_width), int(cam.image_height))
        if size[0] < 50 or size[1] < 50:
            return
        now = Camera(tuple(position), tuple(look_at), float(cam.fov), size)  # type: ignore[arg-type]
        if self.label_camera is not None and not _moved(self.label_camera, now):
            return
        self.label_camera = now
        show_labels(self.client.scene, static, labels_for_view(run, now))

    def _clear(self) -> None:
        self.playing = False
        if self.static is not None:
            self.static.remove()
        if self.robot is not None:
            self.robot.remove()
        self.static = self.robot = self.run = None

    def seek(self, t_s: float) -> Pose | None:
        """Move this client's robot to its logged pose at time t (seconds from the first sample)."""
        with self._lock:
            run = self.run
            if run is None or self.robot is None:
                return None
            self.t_s = min(max(t_s, 0.0), run.duration_s)
            pose = pose_at(run.data, run.t0_s + self.t_s)
            with self.client.atomic():
                self.robot.set_pose(pose)
                self.gui_time.value = round(self.t_s, 1)
                if self.follow:
                    self._follow(pose)
                self.gui_status.content = self._status(pose)
            self.pose = pose
            return pose

    def _follow(self, pose: Pose) -> None:
        cam = self.client.camera
        try:
            offset = tuple(float(p - q) for p, q in zip(cam.position, cam.look_at, strict=True))
        except AssertionError:  # no camera message from the browser yet
            offset = FOLLOW_OFFSET_M
        # Keep the user's orbit and zoom, but never follow from overview distance.
        if math.hypot(*offset) > FOLLOW_MAX_DISTANCE_M:
            offset = FOLLOW_OFFSET_M
        # viser moves look_at along with position, so position goes first.
        cam.position = (pose.x_m + offset[0], pose.y_m + offset[1], offset[2])
        cam.look_at = (pose.x_m, pose.y_m, 0.0)
        if self.robot is not None and self.run is not None:
            self.robot.fit_view(math.hypot(*offset), scene_span_m(self.run))

    def _status(self, pose: Pose) -> str:
        a = ", ".join(f"{v * 57.29578:+.0f}" for v in pose.module_angles_rad)
        state = "playing" if self.playing else "paused"
        # the outcome on its own line: the run's title, which has it too, is cut in the dropdown
        outcome = self.run.outcome if self.run is not None else None
        return (
            (f"**{outcome}**  \n" if outcome else "")
            + f"**t = {self.t_s:.1f} s** ({state}, {speed_label(self.speed)})  \n"
            f"x {pose.x_m:.1f} m, y {pose.y_m:.1f} m, yaw {pose.yaw_rad * 57.29578:.0f} deg  \n"
            f"modules {a} deg"
        )

    def play(self) -> None:
        """Start this client's clock (from the start again if it had reached the end)."""
        with self._lock:
            if self.run is not None and self.t_s >= self.run.duration_s:
                self.seek(0.0)
            self.playing = self.run is not None

    def pause(self) -> None:
        """Stop this client's clock."""
        self.playing = False

    def set_speed(self, speed: float) -> None:
        """Set the playback speed factor (0.1 to 50)."""
        if not SPEEDS[0] <= speed <= SPEEDS[-1]:
            raise ValueError(f"speed {speed} is outside {SPEEDS[0]}..{SPEEDS[-1]}")
        self.speed = speed
        if speed_label(speed) in self.gui_speed.options:
            self.gui_speed.value = speed_label(speed)

    def set_follow(self, follow: bool) -> None:
        """Make the camera follow the robot (keeping the user's viewing offset)."""
        self.follow = follow
        self.gui_follow.value = follow  # unchanged values are not re-sent, so no loop
        if follow and self.pose is not None:
            self.seek(self.t_s)

    def next_event(self) -> float | None:
        """Jump to the next labelled event; return its time or None at the last one."""
        if self.run is None:
            return None
        t = next_event_time(self.run.event_times_s, self.run.t0_s + self.t_s)
        if t is not None:
            self.seek(t - self.run.t0_s)
        return t

    def previous_event(self) -> float | None:
        """Jump to the previous labelled event; return its time or None at the first one."""
        if self.run is None:
            return None
        t = previous_event_time(self.run.event_times_s, self.run.t0_s + self.t_s)
        if t is not None:
            self.seek(t - self.run.t0_s)
        return t

    def tick(self, wall_dt_s: float) -> None:
        """Advance the clock by wall time times speed (called by the server's play loop)."""
        if not self.playing or self.run is None:
            return
        t = self.t_s + wall_dt_s * self.speed
        if t >= self.run.duration_s:
            t = self.run.duration_s
            self.playing = False
        self.seek(t)
