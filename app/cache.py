"""Serialized responses kept in memory, so hot reads skip validation, checks and JSON encoding.

A mission revision never changes once saved, so a response keyed by (mission id, revision) is
valid for as long as the revision exists; the mission list is keyed by the store's write
generation. Thread-safe: sync endpoints fill it from the thread pool.
"""

from __future__ import annotations

import threading
from collections import OrderedDict


class ResponseCache:
    """An LRU of response bodies keyed by (mission id, revision), plus the mission list."""

    def __init__(self, size: int = 256) -> None:
        self.size = size
        self._lock = threading.Lock()
        self._items: OrderedDict[tuple[str, int], bytes] = OrderedDict()
        self._list: tuple[int, bytes] | None = None

    def get(self, ident: str, revision: int) -> bytes | None:
        """The cached body of one revision's response, or None."""
        with self._lock:
            body = self._items.get((ident, revision))
            if body is not None:
                self._items.move_to_end((ident, revision))
            return body

    def put(self, ident: str, revision: int, body: bytes) -> None:
        """Keep a revision's response body."""
        with self._lock:
            self._items[(ident, revision)] = body
            self._items.move_to_end((ident, revision))
            while len(self._items) > self.size:
                self._items.popitem(last=False)

    def forget(self, ident: str) -> None:
        """Drop every revision of a deleted mission."""
        with self._lock:
            for key in [k for k in self._items if k[0] == ident]:
                del self._items[key]

    def get_list(self, generation: int) -> bytes | None:
        """The mission list as of the store's write ``generation``, or None."""
        with self._lock:
            if self._list is not None and self._list[0] == generation:
                return self._list[1]
            return None

    def put_list(self, generation: int, body: bytes) -> None:
        """Keep the mission list of one write generation."""
        with self._lock:
            if self._list is None or self._list[0] <= generation:
                self._list = (generation, body)
