"""Serialized responses kept in memory, so hot reads skip validation, checks and JSON encoding.

A mission revision never changes once saved, so a response keyed by (mission id, revision) is
valid for as long as the revision exists. What is *current* (which revision a mission is at,
and the mission list) changes with every write, so those entries are keyed by the store's write
generation (:attr:`app.store.Store.generation`, bumped by every mission write before the write's
response is sent): an entry filled under generation g is used only while the store is still at
g. Fill an entry only from a read that took the generation *before* reading the database; then
an entry can be older than its generation (refilled at the next read) but never hold a state
older than the writes its generation counts.

Thread-safe: sync endpoints fill it from the thread pool.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from typing import NamedTuple

from app.conditional import body_etag


class Tagged(NamedTuple):
    """A response body and its ETag (sent by :func:`app.conditional.answer`)."""

    body: bytes
    etag: str


class Current(NamedTuple):
    """A mission's current revision and its response body with the revision's ETag."""

    revision: int
    body: bytes
    etag: str


class ResponseCache:
    """An LRU of response bodies keyed by (mission id, revision), plus what is current."""

    def __init__(self, size: int = 256) -> None:
        self.size = size
        self._lock = threading.Lock()
        self._items: OrderedDict[tuple[str, int], bytes] = OrderedDict()
        self._list: tuple[int, Tagged] | None = None
        self._current: dict[str, Current] = {}
        self._current_generation = -1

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
            self._current.pop(ident, None)

    def get_current(self, ident: str, generation: int) -> Current | None:
        """The mission's current response as of the store's write ``generation``, or None."""
        with self._lock:
            if self._current_generation != generation:
                return None
            return self._current.get(ident)

    def put_current(self, ident: str, generation: int, current: Current) -> None:
        """Keep a mission's current response, read from the store at ``generation``."""
        with self._lock:
            if generation > self._current_generation:
                # A write happened: every mission's current entry may be stale.
                self._current = {}
                self._current_generation = generation
            if generation == self._current_generation:
                self._current[ident] = current
                while len(self._current) > self.size:
                    del self._current[next(iter(self._current))]

    def get_list(self, generation: int) -> Tagged | None:
        """The mission list and its ETag as of the store's write ``generation``, or None."""
        with self._lock:
            entry = self._list
        if entry is not None and entry[0] == generation:
            return entry[1]
        return None

    def put_list(self, generation: int, body: bytes) -> Tagged:
        """Keep the mission list of one write generation; return it with its ETag."""
        tagged = Tagged(body, body_etag(body))
        with self._lock:
            if self._list is None or self._list[0] <= generation:
                self._list = (generation, tagged)
        return tagged
