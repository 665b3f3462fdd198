"""Failed credentials counted per client address: sign-ins and bearer tokens alike.

After ``MAX_FAILURES`` failures within ``FAILURE_WINDOW_S`` from one address, further wrong
credentials from it answer 429 until the window passes. A correct token is always let in, even
from a throttled address: an attacker who shares the team's address (a NAT, a proxy not listed
in ``WEED_TRUSTED_PROXIES``) must not be able to lock the team out; guessing stays hopeless for
tokens of at least 16 random characters, and the throttle makes a guessing client visible and
closes its connections (every refusal carries ``Connection: close``).

The address is the connection's peer, or, when that peer is one of ``WEED_TRUSTED_PROXIES``,
the client the proxy names in ``X-Forwarded-For`` (uvicorn's proxy-headers middleware does
that rewrite, and only for the listed proxies).
"""

from __future__ import annotations

import logging
import threading
from collections import deque

MAX_FAILURES = 10
FAILURE_WINDOW_S = 60.0
MAX_ADDRESSES = 10_000  # many addresses (a scan): drop the state rather than grow

log = logging.getLogger("weed.access")


class Failures:
    """Recent failed credentials per client address."""

    def __init__(self) -> None:
        self._seen: dict[str, deque[float]] = {}
        self._lock = threading.Lock()

    def blocked_for(self, client: str, now: float) -> float:
        """Seconds until ``client`` may fail again without a 429 (0: now)."""
        with self._lock:
            times = self._seen.get(client)
            if not times:
                return 0.0
            while times and times[0] <= now - FAILURE_WINDOW_S:
                times.popleft()
            if len(times) < MAX_FAILURES:
                return 0.0
            return times[0] + FAILURE_WINDOW_S - now

    def add(self, client: str, now: float) -> None:
        """Count a failure from ``client``."""
        with self._lock:
            if len(self._seen) > MAX_ADDRESSES:
                self._seen.clear()
            times = self._seen.setdefault(client, deque(maxlen=MAX_FAILURES))
            times.append(now)
            if len(times) == MAX_FAILURES and times[0] > now - FAILURE_WINDOW_S:
                log.warning(
                    "%d failed credentials from %s within %.0f s: throttled",
                    MAX_FAILURES,
                    client,
                    FAILURE_WINDOW_S,
                )


def retry_after(wait_s: float) -> str:
    """The ``Retry-After`` value for a wait, whole seconds rounded up."""
    return str(int(wait_s) + 1)
