"""The retry bookkeeping both engines share: a lost run is tried exactly once more."""

from __future__ import annotations

import doctest
import importlib

import pytest

from weed_core.campaign import retry
from weed_core.campaign.retry import MAX_ATTEMPTS, Attempts


def test_both_engines_count_attempts_with_the_one_helper() -> None:
    # The package exports functions of the engines' names, so the modules are looked up.
    for name in ("weed_core.campaign.local", "weed_core.campaign.dask_engine"):
        assert importlib.import_module(name).Attempts is retry.Attempts
    assert MAX_ATTEMPTS == 2


def test_a_lost_run_is_queued_again_first_then_spent_on_its_second_loss() -> None:
    a = Attempts([0, 1, 2])
    assert a.take() == 0 and a.tries(0) == 1
    assert a.lost(0) is True  # back at the front, ahead of runs 1 and 2
    assert list(a.todo) == [0, 1, 2]
    assert a.take() == 0 and a.tries(0) == 2
    assert a.lost(0) is False  # spent: the engine reports an error row
    assert list(a.todo) == [1, 2]
    a.done(0)
    assert a.tries(0) == 0


def test_a_run_that_never_ran_is_queued_again_without_spending_an_attempt() -> None:
    a = Attempts([7])
    a.take()
    a.again(7)  # its input was lost, not its worker
    assert a.take() == 7 and a.tries(7) == 1
    assert a.lost(7) is True


def test_free_resubmissions_are_bounded_so_a_dying_cluster_ends() -> None:
    a = Attempts([5], max_free=3)
    for _ in range(3):
        assert a.take() == 5
        assert a.again(5) is True
    a.take()
    assert a.again(5) is False  # lost three times already: the engine reports it
    assert a.tries(5) == 1  # none of those counted as an attempt of its own
    a.done(5)
    a.todo.append(5)
    a.take()
    assert a.again(5) is True  # done() forgot it: a new campaign's run starts afresh


def test_an_empty_queue_is_false_and_take_says_so() -> None:
    a = Attempts([])
    assert not a
    with pytest.raises(IndexError):
        a.take()


def test_the_module_examples_hold() -> None:
    assert doctest.testmod(retry).failed == 0
