"""uvicorn's access log, written the same way for less: one line per request, flushed in batches.

uvicorn's own handler cost about 35 us per request (a copy of every record, a colour-aware
formatter, a write and a flush per line): more than the rest of the server's work for a cached
read. :class:`BufferedAccessHandler` formats the plain line itself and writes what gathered at
most every ``flush_interval_s`` (or every ``max_lines``), so a log line appears up to a quarter
of a second late and a hard kill can lose that quarter second of lines. On a terminal it keeps
uvicorn's coloured formatter. :func:`log_config` is uvicorn's logging configuration with this
handler in place of the access handler; ``--log-level warning`` still silences the access log.
"""

from __future__ import annotations

import asyncio
import copy
import http
import logging
import sys
from typing import Any, TextIO

from uvicorn.config import LOGGING_CONFIG

PHRASES = {s.value: s.phrase for s in http.HTTPStatus}


class BufferedAccessHandler(logging.StreamHandler):  # type: ignore[type-arg]
    """Write uvicorn's access log lines to ``stream`` in batches."""

    def __init__(
        self, stream: TextIO | None = None, flush_interval_s: float = 0.25, max_lines: int = 512
    ) -> None:
        super().__init__(stream if stream is not None else sys.stdout)
        self.flush_interval_s = flush_interval_s
        self.max_lines = max_lines
        self._lines: list[str] = []
        isatty = getattr(self.stream, "isatty", None)
        self._plain = not (callable(isatty) and isatty())

    def line(self, record: logging.LogRecord) -> str:
        """The log line of one record, with its newline."""
        args = record.args
        if self._plain and isinstance(args, tuple) and len(args) == 5:
            client, method, path, version, status = args
            phrase = PHRASES.get(status, "") if isinstance(status, int) else ""
            level = record.levelname
            # uvicorn's plain format: 'INFO:     127.0.0.1:5000 - "GET / HTTP/1.1" 200 OK'
            return (
                f'{level}:{" " * (8 - len(level))} {client} - "{method} {path} HTTP/{version}" '
                f"{status} {phrase}\n"
            )
        return self.format(record) + self.terminator

    def emit(self, record: logging.LogRecord) -> None:
        """Queue the record's line; the first line of a batch schedules the write."""
        try:
            self._lines.append(self.line(record))
        except Exception:
            self.handleError(record)
            return
        if len(self._lines) >= self.max_lines:
            self.flush()
        elif len(self._lines) == 1:
            try:
                loop = asyncio.get_running_loop()
            except RuntimeError:  # not on an event loop: nothing would flush later
                self.flush()
            else:
                loop.call_later(self.flush_interval_s, self.flush)

    def flush(self) -> None:
        """Write the queued lines."""
        self.acquire()
        try:
            lines, self._lines = self._lines, []
            if lines and self.stream is not None:
                self.stream.write("".join(lines))
                self.stream.flush()
        except Exception:
            pass  # like StreamHandler.emit: a broken log stream must not stop the server
        finally:
            self.release()


def log_config() -> dict[str, Any]:
    """uvicorn's logging configuration with the buffered access handler."""
    config = copy.deepcopy(LOGGING_CONFIG)
    config["handlers"]["access"] = {
        "formatter": "access",
        "class": "app.accesslog.BufferedAccessHandler",
        "stream": "ext://sys.stdout",
    }
    return config
