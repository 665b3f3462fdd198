"""``weed upload`` / ``weed download`` as a user runs them, against MAVSDK's vehicle side."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from cli_run import weed
from peers import DropProxy, HostilePeer, mavsdk_vehicle

from weed_core.mission.formats import load_mission

MISSIONS = Path(__file__).parents[2] / "missions"
pytestmark = pytest.mark.slow  # each test starts the CLI (a few seconds each under load)


def test_upload_json_then_download_writes_the_same_route(tmp_path: Path) -> None:
    src = MISSIONS / "mod-finale.mission.json"  # three routes, a geofence and a no-go area
    with mavsdk_vehicle() as vehicle:
        up = weed("upload", src, "--link", vehicle.endpoint, "--json", "--convention", "ardupilot")
        assert up.returncode == 0, up.stderr
        summary = json.loads(up.stdout)
        out = tmp_path / "back.mission.json"
        down = weed("download", "--link", vehicle.endpoint, out, "--convention", "ardupilot")
        assert down.returncode == 0, down.stderr
    mission = load_mission(src)
    assert set(summary) >= {"items", "fence_items", "rally_items", "dropped", "vehicle"}
    assert summary["verified"] == []  # every list acked: nothing needed reading back
    assert summary["vehicle"]["system"] == 1 and summary["vehicle"]["component"] == 1
    # home, speed, and the route's waypoints (and their speed changes)
    assert summary["items"] >= 2 + len(mission.primary.waypoints)
    assert summary["fence_items"] == len(mission.geofence.points) + sum(  # type: ignore[union-attr]
        len(a.points) for a in mission.nogo
    ) + sum(len(o.points) for o in mission.obstacles if o.shape == "polygon")
    assert any("2 backup route(s)" in d for d in summary["dropped"])
    back = load_mission(out)
    assert len(back.routes) == 1
    assert [(round(w.lat, 7), round(w.lon, 7)) for w in back.primary.waypoints] == [
        (round(w.lat, 7), round(w.lon, 7)) for w in mission.primary.waypoints
    ]
    assert "home (ArduPilot's item 0) taken as the origin" in down.stderr


def test_bad_endpoint_and_hostile_peer_exit_with_a_message(tmp_path: Path) -> None:
    src = MISSIONS / "mod-qe1-road.mission.json"
    bad = weed("upload", src, "--link", "carrier-pigeon:1")
    assert bad.returncode == 2 and "expected udpin:HOST:PORT" in bad.stderr
    peer = HostilePeer(count=65535)
    try:
        got = weed("download", "--link", peer.endpoint, tmp_path / "x.plan")
    finally:
        peer.close()
    assert got.returncode == 1
    assert "65535 items, more than the 5000 a download takes" in got.stderr
    assert not (tmp_path / "x.plan").exists()


def test_upload_whose_final_ack_is_lost_says_it_read_the_list_back() -> None:
    src = MISSIONS / "mod-qe1-road.mission.json"
    lost = ("MISSION_ACK", {"mission_type": 0, "type": 0})  # the mission list's one ack
    runs = []
    for options in (["--json"], []):
        # a fresh vehicle each: MAVSDK 4.1's vehicle side aborts (std::system_error) when a
        # second ground station process uploads to it, lost ack or not
        with mavsdk_vehicle() as vehicle:
            proxy = DropProxy(vehicle.port, lost)
            try:
                runs.append(weed("upload", src, "--link", proxy.endpoint, *options))
            finally:
                proxy.close()
        assert len(proxy.dropped) == 1, proxy.report()
    up, text = runs
    assert up.returncode == 0, up.stderr
    assert json.loads(up.stdout)["verified"] == ["mission"]
    assert text.returncode == 0, text.stderr
    assert "the mission list's final ack was lost: read back from the vehicle, equal" in text.stdout
