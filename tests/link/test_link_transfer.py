"""Mission upload and download against MAVSDK's vehicle side, through faults, and hostile peers."""

from __future__ import annotations

import math
import time

import pytest
from mission_samples import rich_mission
from peers import (
    Faults,
    FaultyProxy,
    HostilePeer,
    MavsdkVehicle,
    assert_lists_equal,
    connect,
    round_trip,
    same_items,
    wire_key,
)

from weed_core.link import (
    Timing,
    TransferError,
    download_from,
    upload_to,
)
from weed_core.link.items import WirePlan, f32, mission_to_wire
from weed_core.mission.model import Mission

FAST = Timing(timeout_s=0.4, retries=4)


def _mavsdk_key(item: object) -> tuple[object, ...]:
    i: object = item
    raw = (i.param1, i.param2, i.param3, i.param4)  # type: ignore[attr-defined]
    params = tuple("nan" if math.isnan(p) else f32(p) for p in raw)  # float32 as MAVSDK holds it
    return (i.seq, i.frame, i.command, params, i.x, i.y, i.z, i.mission_type)  # type: ignore[attr-defined]


@pytest.mark.parametrize("convention", ["ardupilot", "px4"])
def test_upload_then_download_is_equal_against_mavsdk(
    vehicle: MavsdkVehicle, convention: str
) -> None:
    mission = rich_mission()
    port, peer = connect(vehicle.endpoint)
    try:
        up = upload_to(port, peer, mission, convention=convention, timing=FAST)  # type: ignore[arg-type]
        down = download_from(port, peer, convention=convention, timing=FAST)  # type: ignore[arg-type]
    finally:
        port.close()
    expected, _ = mission_to_wire(mission, convention)  # type: ignore[arg-type]
    assert up.plan == expected or same_items(up.plan.mission, expected.mission)
    # what MAVSDK stored, list by list, is what we sent, in order
    deadline = time.monotonic() + 5
    while len(vehicle.incoming) < 3 and time.monotonic() < deadline:
        time.sleep(0.05)
    stored = {items[0].mission_type if items else -1: items for _, items in vehicle.incoming}
    assert all(result == "SUCCESS" for result, _ in vehicle.incoming)
    assert [_mavsdk_key(i) for i in stored[0]] == [wire_key(i) for i in expected.mission]
    assert [_mavsdk_key(i) for i in stored[1]] == [wire_key(i) for i in expected.fence]
    assert [_mavsdk_key(i) for i in stored[2]] == [wire_key(i) for i in expected.rally]
    # and the download gives the same three lists back
    for kind in ("mission", "fence", "rally"):
        assert same_items(down.plan.of(kind), expected.of(kind)), kind  # type: ignore[arg-type]
    back = down.mission
    route = mission.primary
    assert [(w.lat, w.lon, w.pause_s, w.speed_mps) for w in back.primary.waypoints] == [
        pytest.approx((w.lat, w.lon, w.pause_s, w.speed_mps), abs=1e-7) for w in route.waypoints
    ]
    scans = [w.scan.sweep_deg if w.scan else None for w in back.primary.waypoints]
    assert scans == [w.scan.sweep_deg if w.scan else None for w in route.waypoints]
    assert len(back.nogo) == len(mission.nogo) + sum(
        o.shape == "polygon" for o in mission.obstacles
    )
    assert back.geofence is not None and len(back.geofence.points) == len(mission.geofence.points)  # type: ignore[union-attr]
    assert len(back.rally_points) == len(mission.rally_points)
    if convention == "ardupilot":
        assert expected.mission[0].command == 16 and expected.mission[0].frame == 0
        assert (back.origin.lat, back.origin.lon) == pytest.approx(
            (mission.origin.lat, mission.origin.lon), abs=1e-7
        )
    else:
        assert any("first waypoint is home" in str(n) for n in down.notes)
    assert any("backup route" in str(d) for d in up.dropped)


def test_upload_refuses_a_route_beyond_the_vehicles_capacity(vehicle: MavsdkVehicle) -> None:
    port, peer = connect(vehicle.endpoint)
    try:
        with pytest.raises(TransferError, match="holds 5; nothing was sent"):
            upload_to(port, peer, rich_mission(), capacity=5, timing=FAST)  # type: ignore[arg-type]
    finally:
        port.close()
    time.sleep(0.3)
    assert vehicle.incoming == []


def test_a_vehicle_that_stops_answering_mid_upload_fails_cleanly(vehicle: MavsdkVehicle) -> None:
    proxy = FaultyProxy(vehicle.port, Faults(cut_after=6))  # a heartbeat or two, then requests
    port, peer = connect(proxy.endpoint)
    t0 = time.monotonic()
    try:
        with pytest.raises(TransferError, match="stopped answering"):
            upload_to(port, peer, rich_mission(), timing=FAST)  # type: ignore[arg-type]
    finally:
        port.close()
        proxy.close()
    assert time.monotonic() - t0 < 10  # 0.4 s x 5 tries, not forever
    assert not any(
        result == "SUCCESS" and items and items[0].mission_type == 0
        for result, items in vehicle.incoming
    )


@pytest.mark.slow
@pytest.mark.parametrize(
    ("faults", "must_complete"),
    [
        (Faults(drop=0.2, seed=1), False),
        (Faults(duplicate=0.3, seed=2), True),  # a repeat is harmless to both sides
        # once lost the rally list: a late copy of the rally count had MAVSDK start it over
        # after our last ack (tests/link/test_link_late_count.py replays that exactly)
        (Faults(reorder=0.3, seed=3), False),
        (Faults(drop=0.2, duplicate=0.2, reorder=0.2, seed=4), False),
    ],
    ids=["drop20", "duplicate", "reorder", "all"],
)
def test_link_faults_complete_or_fail_cleanly(
    vehicle: MavsdkVehicle, faults: Faults, must_complete: bool
) -> None:
    """Through loss, repeats and reordering a transfer completes equal, or fails with a message.

    A late resent request sends MAVSDK's vehicle side back in a download; the download walks it
    back to where it is (test_link_late_count.py), but MAVSDK gives the transfer up after five
    such repeats, so a reordering link may still fail. What must never happen is a success with
    wrong or missing items.
    """
    proxy = FaultyProxy(vehicle.port, faults)
    try:
        up, down = round_trip(proxy, Timing(timeout_s=0.3, retries=8))
    except TransferError as exc:
        print(f"OUTCOME failed cleanly: {exc}; faults {proxy.stats}\n{proxy.report()}")
        assert not must_complete, f"{exc}\n{proxy.report()}"
        assert "vehicle" in str(exc)  # a message a person can read, not a bare timeout
        return
    print(f"OUTCOME completed; read back {list(up.verified)}; faults {proxy.stats}")
    assert_lists_equal(down, up, proxy.report)
    assert sum(proxy.stats.values()) > 0  # the faults did happen


def test_a_count_of_65535_amid_garbage_is_refused_quickly() -> None:
    peer = HostilePeer(count=65535)
    port, vehicle = connect(peer.endpoint)
    t0 = time.monotonic()
    try:
        with pytest.raises(TransferError, match="65535 items, more than the 5000"):
            download_from(port, vehicle, timing=FAST)  # type: ignore[arg-type]
    finally:
        port.close()
        peer.close()
    assert time.monotonic() - t0 < 5


def test_a_peer_that_never_sends_items_times_out_with_a_message() -> None:
    peer = HostilePeer(count=3)  # says 3 items, then sends only garbage
    port, vehicle = connect(peer.endpoint)
    try:
        with pytest.raises(TransferError, match="item 0 of 3"):
            download_from(port, vehicle, timing=Timing(timeout_s=0.2, retries=2))  # type: ignore[arg-type]
    finally:
        port.close()
        peer.close()


def test_an_empty_plan_maps_to_nothing_but_home() -> None:
    mission = Mission.model_validate(
        {
            "origin": {"lat": 1, "lon": 2},
            "routes": [{"id": "primary", "waypoints": [{"lat": 1, "lon": 2.001}]}],
        }
    )
    plan, _ = mission_to_wire(mission, "ardupilot")
    assert isinstance(plan, WirePlan) and plan.fence == () and plan.rally == ()
    assert [i.command for i in plan.mission] == [16, 178, 16]
