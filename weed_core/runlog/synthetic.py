"""A synthetic run fed through the Recorder calls, at the simulator's logging rates.

For tests and benchmarks of anything that consumes run logs (reader, web app, replay) without
running the simulator: state 10 Hz, GPS 4 Hz, compass 10 Hz, one sonar ranging every 65 ms in
turn, camera frames during a scan, and events. The robot drives a rounded square with its body
panning, switches to a backup route half way, and its estimate wanders around the truth.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from weed_core.geo import LocalFrame
from weed_core.robot.config import RobotConfig
from weed_core.sim.recorder import (
    WARNING,
    CameraFrame,
    CompassReading,
    Event,
    GpsFix,
    Recorder,
    RunHeader,
    SonarReading,
    StateSample,
)
from weed_core.site import DEFAULT_ORIGIN_LAT, DEFAULT_ORIGIN_LON

ORIGIN_LAT, ORIGIN_LON = DEFAULT_ORIGIN_LAT, DEFAULT_ORIGIN_LON


def synthetic_header(seed: int = 0, with_geojson: bool = True) -> RunHeader:
    """Return a RunHeader with a small mission, the default robot config and a GeoJSON."""
    mission: dict[str, Any] = {
        "format": "weed-mission",
        "version": 1,
        "name": "synthetic square",
        "origin": {"lat": ORIGIN_LAT, "lon": ORIGIN_LON},
        "routes": [{"id": "primary", "waypoints": []}, {"id": "backup", "waypoints": []}],
    }
    geojson = {
        "type": "FeatureCollection",
        "features": [
            {
                "type": "Feature",
                "properties": {"role": "route", "name": "primary", "priority": 0},
                "geometry": {
                    "type": "LineString",
                    "coordinates": [[ORIGIN_LON, ORIGIN_LAT], [ORIGIN_LON + 0.001, ORIGIN_LAT]],
                },
            }
        ],
    }
    return RunHeader(
        mission=mission,
        robot_config=RobotConfig().model_dump(mode="json"),
        seed=seed,
        origin_lat=ORIGIN_LAT,
        origin_lon=ORIGIN_LON,
        mission_geojson=geojson if with_geojson else None,
        extra={"generator": "weed_core.runlog.synthetic"},
    )


def synthetic_run(
    recorder: Recorder,
    duration_s: float = 60.0,
    seed: int = 0,
    *,
    finish: bool = True,
    header: RunHeader | None = None,
) -> int:
    """Feed a synthetic run of ``duration_s`` into ``recorder``; return the number of calls."""
    rng = np.random.default_rng(seed)
    frame = LocalFrame(ORIGIN_LAT, ORIGIN_LON)
    recorder.begin(header or synthetic_header(seed))
    calls = 0
    dt = 0.02  # the simulator's 50 Hz control step
    speed, side = 1.2, 60.0
    next_gps, next_sonar, sonar_i = 0.0, 0.0, 0
    scan_start, scan_end = 0.3 * duration_s, 0.3 * duration_s + 8.0
    temps = [25.0] * 6
    status = "leg"
    recorder.event(Event(0.0, "mission_start", "mission started", data={"routes": 2}))
    steps = round(duration_s / dt)
    for step in range(steps + 1):
        t = step * dt
        s_along = (speed * t) % (4 * side)
        leg, u = divmod(s_along, side)
        heading = math.pi / 2 * leg
        x0, y0 = [(0, 0), (side, 0), (side, side), (0, side)][int(leg)]
        x = x0 + u * math.cos(heading)
        y = y0 + u * math.sin(heading)
        yaw = heading + 0.6 * math.sin(0.4 * t)
        if scan_start <= t < scan_end:
            yaw = heading + (t - scan_start) / 8.0 * 2 * math.pi
            status = "scan"
        elif t >= scan_end and status == "scan":
            status = "leg"
        route = 0 if t < 0.5 * duration_s else 1
        if step % 5 == 0:
            temps = [
                tc + 0.002 * (i + 1) + float(rng.normal(0, 0.01)) for i, tc in enumerate(temps)
            ]
            a = 0.4 * math.sin(0.3 * t)
            # sensor-like noise, so the log compresses as a simulator's would
            n = rng.normal(0.0, 1.0, 12)
            wheels = tuple(float(1.2 + 0.1 * (i - 2.5) + 0.02 * n[i]) for i in range(6))
            angles = (a + 0.005 * n[6], a - 0.1 + 0.005 * n[7], a + 0.1 + 0.005 * n[8])
            recorder.state(
                StateSample(
                    t_s=t,
                    x_m=x,
                    y_m=y,
                    yaw_rad=math.remainder(yaw, 2 * math.pi),
                    est_x_m=x + 0.3 * math.sin(0.05 * t) + 0.05 * n[9],
                    est_y_m=y - 0.2 * math.cos(0.07 * t) + 0.05 * n[10],
                    est_yaw_rad=math.remainder(yaw + 0.02 + 0.01 * n[11], 2 * math.pi),
                    vx_mps=speed * math.cos(heading - yaw),
                    vy_mps=speed * math.sin(heading - yaw),
                    w_radps=0.24 * math.cos(0.4 * t),
                    module_angles_rad=(float(angles[0]), float(angles[1]), float(angles[2])),
                    module_target_angles_rad=(a + 0.01, a - 0.09, a + 0.11),
                    wheel_speeds_mps=(
                        wheels[0],
                        wheels[1],
                        wheels[2],
                        wheels[3],
                        wheels[4],
                        wheels[5],
                    ),
                    driver_temps_c=(temps[0], temps[1], temps[2], temps[3], temps[4], temps[5]),
                    derate_factor=1.0 if t < 0.7 * duration_s else 0.75,
                    speed_scale_k=float(min(1.0, 0.5 + 0.5 * abs(math.sin(0.1 * t)))),
                    slip_mps=abs(0.01 * float(n[0] * n[1])),
                    route_index=route,
                    mode=status,
                )
            )
            recorder.compass(
                CompassReading(
                    t, math.remainder(yaw + rng.normal(0, 0.03), 2 * math.pi), 0.24 + 0.01
                )
            )
            calls += 2
        if t + 1e-9 >= next_gps:
            gx, gy = x + rng.normal(0, 2.0), y + rng.normal(0, 2.0)
            lat, lon = frame.to_geodetic(gx, gy)
            recorder.gps(GpsFix(t, lat, lon, gx, gy, 2.0))
            next_gps += 0.25
            calls += 1
        while t + 1e-9 >= next_sonar:
            rng_m = float(rng.uniform(0.2, 6.0))
            bearing = sonar_i * math.pi / 3
            recorder.sonar(SonarReading(t, sonar_i, bearing, None if rng_m > 5.0 else rng_m))
            sonar_i = (sonar_i + 1) % 6
            next_sonar += 0.065
            calls += 1
        if status == "scan" and step % 25 == 0:
            seen = ("truck",) if abs(math.remainder(yaw, 2 * math.pi)) < 0.3 else ()
            recorder.camera(CameraFrame(t, x, y, yaw, math.radians(60), 40.0, "primary:3", seen))
            calls += 1
            if seen:
                recorder.event(
                    Event(t, "target_identified", "identified truck", data={"id": "truck"})
                )
                calls += 1
        if step and step == steps // 2:
            recorder.event(
                Event(
                    t,
                    "route_switch",
                    "progress timeout: switching to backup",
                    level=WARNING,
                    data={"from": "primary", "to": "backup", "reason": "timeout"},
                )
            )
            calls += 1
    recorder.event(Event(steps * dt, "mission_end", "mission completed"))
    if finish:
        recorder.end({"status": "completed", "reason": "", "sim_time_s": steps * dt})
    return calls + 3
