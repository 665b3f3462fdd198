"""Timeouts for slow clients and a cap on connections per client address, inside uvicorn.

uvicorn closes an idle keep-alive connection (``timeout_keep_alive``) but has no deadline
for a request's headers or body: a client that sends half a request line, or nothing, kept
its connection for ever (1,000 half-open connections were still held after a minute). The
protocol made here adds, per connection:

- a header deadline (``Settings.header_timeout_s``, 10 s): from the connection's first byte
  (or its opening, or the end of the previous response) to the end of the request's headers,
  however the bytes trickle in; past it the client gets ``408`` and the connection closes;
- a body stall timeout (``Settings.body_timeout_s``, 30 s): a request body that receives no
  byte for that long is dropped (the app sees a disconnect); the clock does not run while
  the server itself has paused reading because the app has not taken what it was sent;
- a cap on open connections per client address (``Settings.max_connections_per_client``);
  a connection over it gets ``503`` and is closed at once.
"""

from __future__ import annotations

import asyncio
from collections import Counter
from typing import Any, ClassVar

from uvicorn.protocols.http.httptools_impl import HttpToolsProtocol

_TIMEOUT_408 = (
    b"HTTP/1.1 408 Request Timeout\r\ncontent-type: application/json\r\nconnection: close\r\n"
    b"content-length: %d\r\n\r\n%s"
)
_BUSY_503 = (
    b"HTTP/1.1 503 Service Unavailable\r\ncontent-type: application/json\r\nconnection: close\r\n"
    b"retry-after: 5\r\ncontent-length: %d\r\n\r\n%s"
)


def _response(template: bytes, message: str) -> bytes:
    body = b'{"detail":{"message":"' + message.encode() + b'"}}'
    return template % (len(body), body)


class GuardedHttpTools(HttpToolsProtocol):
    """uvicorn's httptools protocol with header and body deadlines and a per-client cap."""

    header_timeout_s: ClassVar[float] = 10.0
    body_timeout_s: ClassVar[float] = 30.0
    max_per_client: ClassVar[int] = 64
    open_per_client: ClassVar[Counter[str]]

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._peer: str | None = None
        self._deadline: asyncio.TimerHandle | None = None
        self._in_headers = False
        self._in_body = False

    # --- connection ----------------------------------------------------------------------

    def connection_made(self, transport: asyncio.Transport) -> None:  # type: ignore[override]
        """Count the connection against its address; refuse it over the cap."""
        super().connection_made(transport)
        peer = self.client[0] if self.client else ""
        if self.open_per_client[peer] >= self.max_per_client:
            message = f"too many connections from your address (the limit is {self.max_per_client})"
            transport.write(_response(_BUSY_503, message))
            transport.close()
            return
        self.open_per_client[peer] += 1
        self._peer = peer
        self._in_headers = True  # the request line is due from now
        self._arm(self.header_timeout_s, self._header_timeout)

    def connection_lost(self, exc: Exception | None) -> None:
        """Release the address's slot and the timers."""
        self._disarm()
        if self._peer is not None:
            self.open_per_client[self._peer] -= 1
            if self.open_per_client[self._peer] <= 0:
                del self.open_per_client[self._peer]
            self._peer = None
        super().connection_lost(exc)

    # --- request phases ------------------------------------------------------------------

    def on_message_begin(self) -> None:
        """A request starts: its headers are due within the header timeout."""
        super().on_message_begin()
        if not self._in_headers:
            self._in_headers = True
            self._arm(self.header_timeout_s, self._header_timeout)

    def on_headers_complete(self) -> None:
        """Headers are in: the body (if any) must keep coming."""
        super().on_headers_complete()
        self._in_headers = False
        self._in_body = True
        self._arm(self.body_timeout_s, self._body_stalled)

    def on_body(self, body: bytes) -> None:
        """A piece of the body came: the stall clock starts again."""
        super().on_body(body)
        self._arm(self.body_timeout_s, self._body_stalled)

    def on_message_complete(self) -> None:
        """The request is complete: no deadline until the next one begins."""
        super().on_message_complete()
        self._in_body = False
        self._disarm()

    def on_response_complete(self) -> None:
        """The response went out; the next request's headers are due (keep-alive)."""
        super().on_response_complete()
        if not self.transport.is_closing() and not self._in_body:
            self._in_headers = True
            self._arm(max(self.header_timeout_s, self.timeout_keep_alive), self._header_timeout)

    # --- timers --------------------------------------------------------------------------

    def _arm(self, delay: float, callback: Any) -> None:
        self._disarm()
        self._deadline = self.loop.call_later(delay, callback)

    def _disarm(self) -> None:
        if self._deadline is not None:
            self._deadline.cancel()
            self._deadline = None

    def _header_timeout(self) -> None:
        self._deadline = None
        if self.transport.is_closing() or not self._in_headers:
            return
        if self.cycle is None or self.cycle.response_complete:
            message = f"request headers not received within {self.header_timeout_s:g} s"
            self.transport.write(_response(_TIMEOUT_408, message))
        self.transport.close()

    def _body_stalled(self) -> None:
        self._deadline = None
        if self.transport.is_closing() or not self._in_body:
            return
        if self.flow.read_paused:  # we stopped reading, not the client: wait for the app
            self._arm(self.body_timeout_s, self._body_stalled)
            return
        self.logger.info("dropping %s: request body stalled %g s", self._peer, self.body_timeout_s)
        self.transport.close()


def guarded_protocol(
    header_timeout_s: float, body_timeout_s: float, max_per_client: int
) -> type[GuardedHttpTools]:
    """A protocol class for ``uvicorn.run(http=...)`` with these limits."""
    return type(
        "WeedHttpProtocol",
        (GuardedHttpTools,),
        {
            "header_timeout_s": header_timeout_s,
            "body_timeout_s": body_timeout_s,
            "max_per_client": max_per_client,
            "open_per_client": Counter(),
        },
    )
