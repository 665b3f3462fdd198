"""The replay's and the run map's event lists are the simulator's EventKind, not their own."""

from __future__ import annotations

from typing import get_args

from app.replay.model import LABELLED_EVENTS, UNLABELLED_EVENTS
from app.runviews import MAP_EVENTS
from weed_core.records import EventKind

KINDS = frozenset(get_args(EventKind))


def test_labelled_and_unlabelled_events_are_exactly_the_event_kinds() -> None:
    assert LABELLED_EVENTS | UNLABELLED_EVENTS.keys() == KINDS
    assert not LABELLED_EVENTS & UNLABELLED_EVENTS.keys()
    # What a reader of the 3D replay looks for is labelled.
    for kind in ("target_identified", "route_switch", "derate", "disabled", "contact"):
        assert kind in LABELLED_EVENTS
    assert "scan_frame" not in LABELLED_EVENTS  # drawn as frustums


def test_the_run_maps_events_are_event_kinds() -> None:
    assert set(MAP_EVENTS) <= KINDS, set(MAP_EVENTS) - KINDS
