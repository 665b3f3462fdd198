"""Who may open a websocket on the 3D replay's own (viser) port.

viser has no authentication of its own, and a websocket is not bound by a browser's
same-origin rule: any web page the planner visits could open ``ws://127.0.0.1:PORT/run/ID``
and receive a run's scene, and so could any local user. The app's relay
(:mod:`app.routers.replay_proxy`), which checks the sign-in, sends a per-process key in a
header that a browser cannot set; everything else is a *direct* connection:

- with access control on, direct connections are refused: the replay is reached through the
  app, behind its sign-in;
- with it off (loopback, no token, and ``weed replay``), a direct connection must name an
  accepted ``Host`` (DNS rebinding) and, when a browser sends an ``Origin``, come from the
  replay's own page (the Origin's authority equals the Host) or from the app's pages.

The check runs when viser reports a new client, before the client's scene or run list is
built, and a refused client is disconnected with the reason.
"""

from __future__ import annotations

import hmac
import secrets
import urllib.parse
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

KEY_HEADER = "X-Weed-Replay-Key"
LOOPBACK_NAMES = frozenset({"localhost", "127.0.0.1", "::1"})


def _host_name(authority: str) -> str:
    value = authority.strip().lower()
    if value.startswith("["):
        return value[1 : value.find("]")] if "]" in value else value
    if value.count(":") == 1:
        value = value.split(":", 1)[0]
    return value.rstrip(".")


@dataclass(frozen=True)
class ReplayGate:
    """The rule for the replay port's websockets (see the module docstring)."""

    direct: bool = True  # tabs may connect to the port themselves (access control off)
    hosts: frozenset[str] = LOOPBACK_NAMES  # accepted Host names of a direct connection
    app_origins: frozenset[str] = frozenset()  # scheme://host:port of the app's own pages
    key: str = field(default_factory=lambda: secrets.token_urlsafe(32))

    @classmethod
    def for_app(
        cls, access_enabled: bool, hosts: Iterable[str], app_origins: Iterable[str]
    ) -> ReplayGate:
        """The gate of the app's replay server."""
        return cls(
            direct=not access_enabled,
            hosts=frozenset(h.lower() for h in hosts) | LOOPBACK_NAMES,
            app_origins=frozenset(o.lower().rstrip("/") for o in app_origins),
        )

    def refusal(self, headers: Mapping[str, str]) -> str | None:
        """Why a websocket handshake with these headers is refused, or None to let it in."""
        key = headers.get(KEY_HEADER)
        if key is not None:
            if hmac.compare_digest(key.encode(), self.key.encode()):
                return None
            return "the replay key is not valid"
        if not self.direct:
            return "the 3D replay answers through the app only: open it from the app (/replay/)"
        host = headers.get("Host", "")
        if _host_name(host) not in self.hosts:
            return f"the 3D replay does not answer for host {_host_name(host)!r}"
        origin = headers.get("Origin")
        if origin is None:
            return None  # not a browser: a program on this machine, like the app itself
        value = origin.strip().lower().rstrip("/")
        if urllib.parse.urlsplit(value).netloc == host.strip().lower():
            return None  # the replay's own page
        if value in self.app_origins:
            return None
        return f"cross-origin replay connection refused: Origin {value!r}"
