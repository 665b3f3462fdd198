"""A late copy of our MISSION_COUNT reopens a list the vehicle had stored: it must end whole.

Under reordering, a MISSION_COUNT we resent (the vehicle's first request was still on its way)
can reach the vehicle after the list's last item. The vehicle then starts that list over and asks
for item 0. MAVSDK's MissionRawServer, left unanswered, gives up after its retries and keeps
what it got of the new transfer: nothing, so the list it held is gone while we had said the
upload succeeded (issue 23's reorder failure: the download back had no rally item). These
tests replay that copy deterministically against MAVSDK; ``test_link_reopen.py`` has the cases
a crafted vehicle shows better (a reopened list the vehicle does not finish fails the upload).

A late copy of one of our requests in a download sends MAVSDK's vehicle side back to that item,
after which it answers no request but the one for the item after it: the download walks it
back.
"""

from __future__ import annotations

import time

import pytest
from peers import LISTS, LateCopyProxy, MavsdkVehicle, assert_lists_equal, rich_plan, round_trip

from weed_core.link import Timing


def _finished(vehicle: MavsdkVehicle) -> list[tuple[str, int, int | None]]:
    """MAVSDK's ended incoming transfers: result, item count, list (BUSY: a count it ignored)."""
    return [
        (result, len(items), items[0].mission_type if items else None)
        for result, items in vehicle.incoming
        if result != "BUSY"
    ]


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["fence", "rally"])
def test_a_late_count_copy_does_not_cost_the_vehicle_its_list(
    vehicle: MavsdkVehicle, kind: str
) -> None:
    """fence: reopened while we upload the rally list; rally: reopened after our last ack."""
    code = LISTS.index(kind)
    last = len(rich_plan().of(kind)) - 1  # type: ignore[arg-type]
    count: dict[str, int] = {"mission_type": code}
    proxy = LateCopyProxy(
        vehicle.port, ("MISSION_COUNT", count), ("MISSION_ITEM_INT", {**count, "seq": last})
    )

    def reopened_transfer_ended() -> None:  # one way or the other, before we look
        deadline = time.monotonic() + 8
        while len(_finished(vehicle)) < 4 and time.monotonic() < deadline:
            time.sleep(0.05)

    # retries enough to outwait MAVSDK's reopened transfer (6 x 0.5 s) in the rally upload
    timing = Timing(timeout_s=0.4, retries=10)
    up, down = round_trip(proxy, timing, between=reopened_transfer_ended)
    assert proxy.replayed == 1, proxy.report()
    # MAVSDK took the late copy as a new upload of that list, and both times ended holding it
    # whole (unanswered, the second ends as ('TIMEOUT', 0, None): the list is gone)
    sizes = [("SUCCESS", len(up.plan.of(name)), n) for n, name in enumerate(LISTS)]  # type: ignore[arg-type]
    assert _finished(vehicle) == sorted([*sizes, sizes[code]], key=lambda s: s[2]), proxy.report()
    assert_lists_equal(down, up, proxy.report)


@pytest.mark.slow
@pytest.mark.parametrize("item_held", [False, True], ids=["in-order", "item-held"])
def test_a_late_request_copy_in_a_download_is_walked_back(
    vehicle: MavsdkVehicle, item_held: bool
) -> None:
    """MAVSDK, sent back to item 3 by a late request, then ignores our request for item 5.

    item-held: the link also holds item 4 back behind the old item 3 sent again, so item 3 comes
    before item 4 (no sign yet that the vehicle is behind) and the walk starts only at item 5.
    """
    route: dict[str, int] = {"mission_type": 0}
    proxy = LateCopyProxy(
        vehicle.port,
        ("MISSION_REQUEST_INT", {**route, "seq": 3}),
        ("MISSION_REQUEST_INT", {**route, "seq": 4}),
        hold=("MISSION_ITEM_INT", {**route, "seq": 4}) if item_held else None,
    )
    up, down = round_trip(proxy, Timing(timeout_s=0.4, retries=4))
    assert proxy.replayed == 1, proxy.report()
    assert ("held" in proxy.report()) == item_held, proxy.report()
    assert_lists_equal(down, up, proxy.report)
