"""Where the Dask engine places runs, and whose fault a worker's death is (no cluster)."""

from __future__ import annotations

import doctest

from weed_core.campaign import placement
from weed_core.campaign.placement import Death, Slots, Verdict, last_death, verdict
from weed_core.campaign.retry import Attempts


def test_only_a_run_alone_on_the_worker_that_died_is_guilty() -> None:
    assert verdict("a", Death(frozenset({"a"}))) is Verdict.GUILTY
    assert verdict("a", Death(frozenset({"a", "b"}))) is Verdict.SHARED
    assert verdict("b", Death(frozenset({"a", "b"}))) is Verdict.SHARED
    # Not processing there (its result was lost with it, or it came too late), or a worker
    # retired on purpose: nobody's fault.
    assert verdict("c", Death(frozenset({"a"}))) is Verdict.ABSENT
    assert verdict("a", Death(frozenset({"a"}), expected=True)) is Verdict.ABSENT


def test_the_last_removal_in_a_workers_log_is_its_death() -> None:
    # The shape of the scheduler's own events (distributed's Scheduler.remove_worker).
    events = [
        (1.0, {"action": "add-worker"}),
        (2.0, {"action": "remove-worker", "processing-tasks": {"old"}, "expected": False}),
        (3.0, {"action": "worker-status-change", "status": "running"}),
        (4.0, {"action": "remove-worker", "processing-tasks": {"k1", "k2"}, "expected": True}),
        (5.0, "a message that is not a dict"),
    ]
    assert last_death(events) == Death(frozenset({"k1", "k2"}), expected=True)
    assert last_death(events[:1]) is None


def test_runs_go_where_there_is_most_room_counting_other_clients_tasks() -> None:
    s = Slots()
    s.refresh({"a": 2, "b": 2, "c": 1}, {"a": ["theirs"], "b": [], "c": []})
    assert [s.free(w) for w in "abc"] == [1, 2, 1]
    placed = []
    while (w := s.for_next()) is not None:
        s.place(w, f"k{len(placed)}")
        placed.append(w)
    assert sorted(placed) == ["a", "b", "b", "c"]  # one run per free thread, never more
    # Our own runs are not counted twice when the scheduler lists them as processing.
    s.refresh({"a": 2, "b": 2, "c": 1}, {"a": ["theirs", "k1"], "b": ["k0", "k2"], "c": []})
    assert s.others == {"a": 1, "b": 0, "c": 0} and s.for_next() is None


def test_a_run_that_must_run_alone_waits_for_a_worker_drained_of_runs() -> None:
    s = Slots()
    s.refresh({"a": 2, "b": 2}, {"a": [], "b": []})
    for key, w in (("x1", "a"), ("x2", "a"), ("y1", "b")):
        s.place(w, key)
    assert s.idle() is None
    s.drain(1)  # one lone run waits: the least loaded worker takes no new run
    assert s.reserved == {"b"} and s.free("b") == 0 and s.for_next() is None
    s.remove("b", "y1")
    assert s.idle() == "b"
    s.place("b", "lone", alone=True)
    assert s.free("b") == 0 and not s.reserved  # nothing else goes next to it
    s.remove("a", "x1")
    assert s.for_next() == "a"
    s.remove("b", "lone")
    assert s.free("b") == 2


def test_a_worker_that_left_takes_no_runs_and_its_runs_are_gone() -> None:
    s = Slots()
    s.refresh({"a": 1, "b": 1}, {})
    s.place("a", "k")
    s.left("a")
    assert s.for_next() == "b" and s.gone() == {"a"}
    s.remove("a", "k")
    assert s.gone() == set()


def test_the_queue_hands_out_runs_past_those_kept_for_an_idle_worker() -> None:
    a = Attempts([7, 1, 2])
    assert len(a) == 3
    assert a.take(skip={7}) == 1 and list(a.todo) == [7, 2]
    assert a.take_run(7) == 7 and a.tries(7) == 1 and len(a) == 1


def test_the_module_examples_hold() -> None:
    assert doctest.testmod(placement).failed == 0
