"""``/api/config`` carries the browser's domain numbers, from where weed_core defines them."""

from __future__ import annotations

import httpx
from api_samples import small_mission

from weed_core.robot.config import RobotConfig
from weed_core.site import DEFAULT_ORIGIN_LAT, DEFAULT_ORIGIN_LON


def test_config_gives_the_robot_speeds_and_the_default_origin(client: httpx.Client) -> None:
    body = client.get("/api/config").json()
    robot = RobotConfig()
    assert body["robot"] == {
        "conservative_speed_mps": robot.conservative_speed_mps,
        "maximum_speed_mps": robot.maximum_speed_mps,
        "max_body_accel_mps2": robot.max_body_accel_mps2,
    }
    assert body["default_origin"] == {"lat": DEFAULT_ORIGIN_LAT, "lon": DEFAULT_ORIGIN_LON}


def test_the_server_estimate_follows_the_missions_speed_override(client: httpx.Client) -> None:
    """What the browser's quick estimate applies on top of /api/config, the server applies too."""
    plain = small_mission("default speed", n=4, step_deg=0.001)
    slow = {**plain, "settings": {**plain["settings"], "robot": {"conservative_speed_mps": 0.4}}}
    times = []
    for mission in (plain, slow):
        r = client.post("/api/missions/validate", json=mission)
        assert r.status_code == 200, r.text
        times.append(r.json()["estimate"]["routes"][0]["drive_time_s"])
    # Three legs of about 70 m: twice the time at half the speed, less the acceleration ramps.
    assert 1.9 < times[1] / times[0] < 2.05, times
