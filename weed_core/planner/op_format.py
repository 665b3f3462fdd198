"""Read the classic orienteering instance text format (Tsiligirides, Chao et al., KU Leuven CIB).

The first line is ``Tmax P`` (the budget and the number of paths, 1 here), then one
``x y score`` line per point; point 0 is the start, point 1 the end, distances Euclidean and not
rounded. Fields are separated by any white space; blank lines are ignored; CRLF is accepted.
Reading is bounded: a file over :data:`MAX_BYTES` or with more than ``MAX_NODES`` points is
refused before it is parsed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from weed_core.planner.orienteering import MAX_NODES, OrienteeringProblem

MAX_BYTES = 1 << 20  # 1 MiB: MAX_NODES points of three 20-digit numbers fit in a tenth of it


class InstanceFormatError(ValueError):
    """A classic instance file that cannot be read; the message names file, line and field."""

    def __init__(self, source: str, line: int | None, field: str | None, message: str) -> None:
        where = source if line is None else f"{source}: line {line}"
        if field is not None:
            where += f": {field}"
        super().__init__(f"{where}: {message}")


@dataclass(frozen=True)
class OrienteeringInstance:
    """A classic instance: budget ``tmax`` and points ``xy`` (P, 2) with their ``score`` (P,)."""

    tmax: float
    xy: NDArray[np.float64]
    score: NDArray[np.float64]

    def problem(self) -> OrienteeringProblem:
        """Return the instance as an orienteering problem: Euclidean costs, 0 -> 1, no service."""
        diff = self.xy[:, None, :] - self.xy[None, :, :]
        cost = np.sqrt((diff**2).sum(axis=-1))
        return OrienteeringProblem(
            cost=cost,
            prize=self.score,
            service=np.zeros(len(self.score)),
            budget=self.tmax,
            start=0,
            end=1,
        )


def read_instance(path: Path) -> OrienteeringInstance:
    """Read the instance file at ``path``, refusing one over :data:`MAX_BYTES` unread."""
    try:
        with path.open("rb") as f:
            data = f.read(MAX_BYTES + 1)
    except OSError as exc:
        raise InstanceFormatError(str(path), None, None, exc.strerror or str(exc)) from exc
    return parse_instance(data, str(path))


def parse_instance(data: bytes, source: str = "<input>") -> OrienteeringInstance:
    """Parse an instance from ``data``; errors name ``source``, the line and the field."""
    if len(data) > MAX_BYTES:
        raise InstanceFormatError(source, None, None, f"larger than {MAX_BYTES} bytes")
    try:
        text = data.decode("ascii")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise InstanceFormatError(source, line, None, "not plain ASCII text") from exc
    rows = [(no, line.split()) for no, line in enumerate(text.splitlines(), 1) if line.strip()]
    if not rows:
        raise InstanceFormatError(source, None, None, "empty: expected a 'Tmax P' line")
    head_no, head = rows[0]
    if len(head) != 2:
        raise InstanceFormatError(
            source, head_no, None, f"expected 2 fields 'Tmax P', got {len(head)}"
        )
    tmax = _number(source, head_no, "Tmax", head[0])
    paths = _number(source, head_no, "P", head[1])
    if paths != 1:
        raise InstanceFormatError(source, head_no, "P", f"only 1 path is supported, got {head[1]}")
    points = rows[1:]
    if len(points) < 2:
        raise InstanceFormatError(
            source, None, None, f"{len(points)} point(s): need a start and an end"
        )
    if len(points) > MAX_NODES:
        raise InstanceFormatError(source, None, None, f"{len(points)} points, at most {MAX_NODES}")
    values = np.empty((len(points), 3))
    for k, (no, fields) in enumerate(points):
        if len(fields) != 3:
            raise InstanceFormatError(
                source, no, None, f"expected 3 fields 'x y score', got {len(fields)}"
            )
        for j, name in enumerate(("x", "y", "score")):
            values[k, j] = _number(source, no, name, fields[j])
    return OrienteeringInstance(tmax=tmax, xy=values[:, :2].copy(), score=values[:, 2].copy())


def _number(source: str, line: int, field: str, text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise InstanceFormatError(source, line, field, f"not a number: {text[:40]!r}") from None
    if not math.isfinite(value):
        raise InstanceFormatError(source, line, field, f"not a finite number: {text[:40]!r}")
    if value < 0 and field in ("Tmax", "P", "score"):
        raise InstanceFormatError(source, line, field, f"must be >= 0, got {text[:40]}")
    return value
