"""A synthetic run for tests, benchmarks and ``weed replay --demo``: a square with turning modules.

The robot drives a square (side ``side_m``) at constant speed while its three modules swing
sinusoidally, stops at each corner for a full camera scan (frames every 15 deg; at the first corner
those facing the truck identify it), and records the events of a mission. The mission carries known
obstacles (a building, a wall), world-only items (a fence, a steep bank) and two targets, so
every kind of scene item is exercised. Deterministic: no randomness at all.
"""

from __future__ import annotations

import math
from typing import Any

from weed_core.geo import LocalFrame
from weed_core.mission.model import Mission
from weed_core.robot.config import RobotConfig
from weed_core.runlog.data import RunData, from_memory
from weed_core.sim.recorder import (
    CameraFrame,
    Event,
    MemoryRecorder,
    RunHeader,
    StateSample,
)
from weed_core.site import DEFAULT_ORIGIN_LAT, DEFAULT_ORIGIN_LON

ORIGIN = (DEFAULT_ORIGIN_LAT, DEFAULT_ORIGIN_LON)


def _ll(frame: LocalFrame, x: float, y: float) -> dict[str, float]:
    lat, lon = frame.to_geodetic(x, y)
    return {"lat": lat, "lon": lon}


def demo_mission(side_m: float = 40.0) -> Mission:
    """Build the square mission the synthetic run follows (corners at (0,0)..(side, side))."""
    f = LocalFrame(*ORIGIN)
    s = side_m
    corners = [(0.0, 0.0), (s, 0.0), (s, s), (0.0, s), (0.0, 0.0)]
    raw: dict[str, Any] = {
        "name": "demo square",
        "origin": {"lat": ORIGIN[0], "lon": ORIGIN[1]},
        "routes": [
            {"id": "primary", "waypoints": [_ll(f, x, y) for x, y in corners]},
            {"id": "backup", "waypoints": [_ll(f, 0, 0), _ll(f, s / 2, s / 2), _ll(f, 0, s)]},
        ],
        "obstacles": [
            {
                "id": "house",
                "kind": "building",
                "height_m": 6.0,
                "points": [_ll(f, x, y) for x, y in ((10, 10), (25, 10), (25, 20), (10, 20))],
            },
            {
                "id": "wall1",
                "kind": "wall",
                "shape": "line",
                "width_m": 0.4,
                "height_m": 2.0,
                "points": [_ll(f, 10, 28), _ll(f, 30, 28)],
            },
        ],
        "nogo": [
            {"id": "pond", "points": [_ll(f, x, y) for x, y in ((-15, 5), (-5, 5), (-5, 15))]}
        ],
        "world": {
            "obstacles": [
                {
                    "id": "fence1",
                    "kind": "fence",
                    "shape": "line",
                    "width_m": 0.1,
                    "height_m": 1.5,
                    "points": [_ll(f, s + 5, -5), _ll(f, s + 5, s / 2)],
                }
            ],
            "hazards": [
                {"id": "bank1", "points": [_ll(f, x, y) for x, y in ((-8, 25), (-3, 25), (-3, 35))]}
            ],
            "targets": [
                {"id": "truck", "kind": "technical", "size_m": 3.0, **_ll(f, s + 10, 10.0)},
                {"id": "ied1", "kind": "ied", "size_m": 0.5, **_ll(f, -20, -20)},
            ],
        },
    }
    return Mission.model_validate(raw)


def demo_run(
    duration_s: float = 120.0, rate_hz: float = 10.0, side_m: float = 40.0, speed_mps: float = 0.8
) -> RunData:
    """Make a synthetic run of a given length (laps of the square repeat to fill it)."""
    rec = demo_recorder(duration_s, rate_hz, side_m, speed_mps)
    return from_memory(rec)


def demo_recorder(
    duration_s: float, rate_hz: float, side_m: float, speed_mps: float
) -> MemoryRecorder:
    """Fill a MemoryRecorder with the synthetic run (see :func:`demo_run`)."""
    mission = demo_mission(side_m)
    rec = MemoryRecorder()
    rec.begin(
        RunHeader(
            mission=mission.model_dump(mode="json"),
            robot_config=RobotConfig().model_dump(mode="json"),
            seed=0,
            origin_lat=ORIGIN[0],
            origin_lon=ORIGIN[1],
            source="synthetic",
        )
    )
    leg_s = side_m / speed_mps
    scan_s = 12.0  # 360 deg at 30 deg/s
    lap_s = 4.0 * (leg_s + scan_s)
    n = round(duration_s * rate_hz) + 1
    rec.event(Event(0.0, "mission_start", "demo square"))
    last_phase = (-1, -1)
    hfov = math.radians(60.0)
    target_bearing = math.atan2(10.0, 10.0)  # from the first corner (side, 0) to the truck
    for k in range(n):
        t = k / rate_hz
        lap, tl = divmod(t, lap_s)
        leg = min(int(tl // (leg_s + scan_s)), 3)
        tp = tl - leg * (leg_s + scan_s)
        heading = leg * math.pi / 2.0
        cx, cy = [(0.0, 0.0), (side_m, 0.0), (side_m, side_m), (0.0, side_m)][leg]
        if tp < leg_s:
            d = tp * speed_mps
            x, y, yaw, mode = cx + d * math.cos(heading), cy + d * math.sin(heading), heading, "leg"
            v = speed_mps
        else:
            ts = tp - leg_s
            end = [(side_m, 0.0), (side_m, side_m), (0.0, side_m), (0.0, 0.0)][leg]
            x, y, mode, v = end[0], end[1], "scan", 0.0
            yaw = math.remainder(heading + 2.0 * math.pi * ts / scan_s, 2.0 * math.pi)
            phase = (int(lap), leg)
            if phase != last_phase:
                last_phase = phase
                rec.event(Event(t, "waypoint_reached", f"corner {leg + 1}", data={"lap": lap}))
                rec.event(Event(t, "scan_start", f"scan at corner {leg + 1}"))
        swing = 0.6 * math.sin(2.0 * math.pi * t / 7.0)
        angles = (swing, -swing, 0.5 * swing)
        rec.state(
            StateSample(
                t_s=t, x_m=x, y_m=y, yaw_rad=yaw, est_x_m=x + 0.3, est_y_m=y - 0.2,
                est_yaw_rad=yaw, vx_mps=v, vy_mps=0.0, w_radps=0.0,
                module_angles_rad=angles, module_target_angles_rad=angles,
                wheel_speeds_mps=(v,) * 6, driver_temps_c=(30.0 + t / 100.0,) * 6,
                derate_factor=1.0, speed_scale_k=1.0, slip_mps=0.0, route_index=0, mode=mode,
            )
        )  # fmt: skip
        # A frame every 1.5 s while driving, every 0.5 s (15 deg) while scanning.
        step = 15 if mode == "leg" else 5
        if k % step == 0:
            seen: tuple[str, ...] = ()
            off = math.remainder(yaw - target_bearing, 2.0 * math.pi)
            if mode == "scan" and leg == 0 and abs(off) < hfov / 2:
                seen = ("truck",)
            scan_id = f"primary:{leg + 1}" if mode == "scan" else None
            rec.camera(CameraFrame(t, x, y, yaw, hfov, 40.0, scan_id, seen))
            if seen:
                rec.event(Event(t, "target_identified", "truck", data={"target": "truck"}))
    rec.event(Event(n / rate_hz, "mission_end", "completed"))
    rec.end({"status": "completed", "reason": "synthetic", "sim_time_s": duration_s})
    return rec
