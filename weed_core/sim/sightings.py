"""What the camera has seen during a run: targets identified and detected, and scan frames.

A target is identified once (the first frame with enough pixels across it) and detected once
(too few pixels to say what it is), before any identification; both are logged as events with
the pose they were seen from. Frames taken for a scan, or that saw something, go to the recorder.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from weed_core.mission.model import Mission
from weed_core.sensors import Camera
from weed_core.sim.recorder import INFO, WARNING, CameraFrame, EventKind, Recorder

Emit = Callable[[EventKind, str, int, dict[str, Any]], None]


class Sightings:
    """The camera of one run with the targets it has identified or detected so far."""

    def __init__(
        self, mission: Mission, camera: Camera, recorder: Recorder | None, emit: Emit
    ) -> None:
        self.camera = camera
        self.rec = recorder
        self.emit = emit
        self.identified: dict[str, dict[str, Any]] = {}
        self.detected: set[str] = set()
        self._names = {
            t.id: f"{t.name!r} ({t.id})" if t.name and t.name != t.id else t.id
            for t in mission.world.targets
        }

    def look(self, t: float, x: float, y: float, yaw: float, scan_id: str | None) -> None:
        """Take one frame from the true pose at time ``t`` (for scan ``scan_id``, or none)."""
        yaw = math.remainder(yaw, math.tau)  # the plant's yaw keeps counting turns
        seen, glimpsed = self.camera.look(x, y, yaw)
        for tid in seen:
            if tid not in self.identified:
                pose = {"x_m": round(x, 3), "y_m": round(y, 3), "yaw_rad": round(yaw, 4)}
                self.identified[tid] = {"id": tid, "t_s": round(t, 3), "pose": pose}
                what = self._names.get(tid, tid)
                self.emit("target_identified", f"identified {what}", WARNING, {"id": tid, **pose})
        for tid in glimpsed:
            if tid not in self.detected and tid not in self.identified:
                self.detected.add(tid)
                pose = {"x_m": round(x, 3), "y_m": round(y, 3), "yaw_rad": round(yaw, 4)}
                what = self._names.get(tid, tid)
                self.emit("target_detected", f"detected {what}", INFO, {"id": tid, **pose})
        rec = self.rec
        if rec is not None and (scan_id is not None or seen):
            cam = self.camera
            rec.camera(CameraFrame(t, x, y, yaw, cam.hfov_rad, cam.range_m, scan_id, seen))
        if scan_id is not None:
            self.emit("scan_frame", f"frame at {scan_id}", 1, {"scan_id": scan_id})

    def identified_in_order(self) -> list[dict[str, Any]]:
        """Return the identifications in the order they happened."""
        return sorted(self.identified.values(), key=lambda d: d["t_s"])
