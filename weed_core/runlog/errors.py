"""Errors of the run-log reader: one hierarchy whose classes write their own messages.

Every error names the file and the problem, so the web app can show it to whoever uploaded the
log and answer 4xx without a stack trace.
"""

from __future__ import annotations

from pathlib import Path


class RunLogError(Exception):
    """A run log cannot be read; ``path`` names the file, ``problem`` says why."""

    def __init__(self, path: str | Path, problem: str) -> None:
        self.path = str(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")


class NotMcapError(RunLogError):
    """The file does not start with the MCAP magic."""

    def __init__(self, path: str | Path, head: bytes) -> None:
        super().__init__(path, f"not an MCAP file (starts with {head[:8]!r})")


class LogTooLargeError(RunLogError):
    """The file (or a record in it) is larger than the reader accepts."""

    def __init__(
        self, path: str | Path, what: str, size: int, limit: int, unit: str = "bytes"
    ) -> None:
        self.size = size
        self.limit = limit
        super().__init__(path, f"{what} is {size} {unit}, over the limit of {limit} {unit}")


class CorruptLogError(RunLogError):
    """A record is malformed: a length beyond the file, an unknown compression, bad data."""

    def __init__(self, path: str | Path, offset: int, detail: str) -> None:
        self.offset = offset
        super().__init__(path, f"corrupt record at byte {offset}: {detail}")


class EmptyLogError(RunLogError):
    """The file is MCAP but holds nothing a run can be built from."""

    def __init__(self, path: str | Path, detail: str) -> None:
        super().__init__(path, f"no run in this log: {detail}")
