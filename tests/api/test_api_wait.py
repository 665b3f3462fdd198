"""The shared wait helpers fail when they should: a timeout names what it waited for, and a
missing run or campaign fails at once on its 404 instead of polling until the timeout."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import httpx
import pytest
from api_wait import poll, wait_campaign, wait_run


def test_poll_returns_the_first_answer_that_is_ready() -> None:
    answers = iter(range(10))
    assert poll(lambda: next(answers), lambda n: n >= 3, "three", timeout_s=5, interval_s=0) == 3


def test_a_poll_that_times_out_names_what_it_waited_for_and_the_last_answer() -> None:
    with pytest.raises(AssertionError) as caught:
        poll(lambda: "no", lambda a: a == "yes", "never said yes", timeout_s=0.2, interval_s=0.05)
    assert str(caught.value) == "never said yes within 0.2 s; the last answer: no"


@pytest.mark.parametrize(
    ("wait", "path"),
    [(wait_run, "/api/runs/nope"), (wait_campaign, "/api/campaigns/nope")],
    ids=["run", "campaign"],
)
def test_waiting_for_what_does_not_exist_fails_on_its_404(
    client: httpx.Client, wait: Callable[..., dict[str, Any]], path: str
) -> None:
    with pytest.raises(AssertionError) as caught:
        wait(client, "nope", timeout_s=60)
    assert str(caught.value).startswith(f"GET {path}: 404")
