"""Start runs and wait, over HTTP, for what a real server does in the background.

One poll loop serves the API, browser and replay tests and the schema fuzzer's seeding, so a
wait that times out says the same everywhere: what it waited for, how long, and the last answer.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Collection
from typing import Any, TypeVar

import httpx

T = TypeVar("T")

# What a run or a campaign is before it has finished; every other status is an end.
ACTIVE = frozenset({"queued", "running"})


def poll(
    fetch: Callable[[], T],
    ready: Callable[[T], bool],
    what: str,
    timeout_s: float = 120.0,
    interval_s: float = 0.1,
) -> T:
    """Call ``fetch`` until ``ready`` holds for its answer, and return that answer.

    Raises AssertionError naming ``what`` and the last answer once ``timeout_s`` has passed.
    """
    deadline = time.monotonic() + timeout_s
    while True:
        answer = fetch()
        if ready(answer):
            return answer
        if time.monotonic() >= deadline:
            raise AssertionError(f"{what} within {timeout_s:g} s; the last answer: {answer}")
        time.sleep(interval_s)


def get_json(c: httpx.Client, path: str) -> Any:
    """GET ``path`` and return its JSON body, failing on anything but a 200."""
    r = c.get(path)
    assert r.status_code == 200, f"GET {path}: {r.status_code} {r.text[:300]}"
    return r.json()


def _wait_status(
    c: httpx.Client,
    path: str,
    statuses: Collection[str] | None,
    timeout_s: float,
    interval_s: float = 0.1,
) -> dict[str, Any]:
    """Poll ``path`` until its status is one of ``statuses`` (None: any but queued or running)."""
    wanted = "finish" if statuses is None else f"reach {sorted(statuses)}"

    def ready(state: dict[str, Any]) -> bool:
        status = state["status"]
        return status not in ACTIVE if statuses is None else status in statuses

    return poll(lambda: get_json(c, path), ready, f"{path} did not {wanted}", timeout_s, interval_s)


def start_run(c: httpx.Client, mission_id: str, seed: int | None = None) -> str:
    """Start a simulation of a stored mission (the server picks the seed when None); its id."""
    r = c.post(f"/api/missions/{mission_id}/runs", json={} if seed is None else {"seed": seed})
    assert r.status_code == 202, r.text
    ident: str = r.json()["id"]
    return ident


def wait_run(
    c: httpx.Client,
    run_id: str,
    statuses: Collection[str] | None = None,
    timeout_s: float = 120.0,
    interval_s: float = 0.1,
) -> dict[str, Any]:
    """Poll a run until its status is one of ``statuses`` (None: until it has finished)."""
    return _wait_status(c, f"/api/runs/{run_id}", statuses, timeout_s, interval_s)


def wait_campaign(
    c: httpx.Client,
    ident: str,
    statuses: Collection[str] | None = None,
    timeout_s: float = 120.0,
) -> dict[str, Any]:
    """Poll a campaign until its status is one of ``statuses`` (None: until it has finished)."""
    return _wait_status(c, f"/api/campaigns/{ident}", statuses, timeout_s)


def wait_campaign_runs(
    c: httpx.Client, ident: str, done: int, timeout_s: float = 120.0
) -> dict[str, Any]:
    """Poll a campaign until at least ``done`` of its runs have finished."""
    return poll(
        lambda: get_json(c, f"/api/campaigns/{ident}"),
        lambda camp: camp["progress"]["done"] >= done,
        f"campaign {ident} did not have {done} runs done",
        timeout_s,
    )
