"""Progress checkers, Nav2 style: strategies behind ``check(x, y, t) -> ok`` and ``reset``.

``displacement``: the robot must move more than ``radius_m`` (straight-line displacement from a
baseline, not path length, so circling in place is no progress) within ``time_allowance_s``.
The pose fed in is the filtered estimate: raw GPS fixes wander by metres and would count as
progress on their own.
"""

from __future__ import annotations

from typing import Protocol


class ProgressChecker(Protocol):
    """Decides whether the robot is still making progress."""

    def check(self, x_m: float, y_m: float, t_s: float) -> bool:
        """Return False once progress has stalled for longer than the allowance."""

    def reset(self) -> None:
        """Forget the baseline (new goal, new route, after a deliberate stop)."""


class DisplacementProgressChecker:
    """Moved more than radius_m from the baseline within time_allowance_s."""

    description = "displacement beyond a radius within a time allowance (Nav2 simple)"

    def __init__(self, radius_m: float, time_allowance_s: float) -> None:
        self.radius_m = radius_m
        self.time_allowance_s = time_allowance_s
        self._r2 = radius_m * radius_m
        # The baseline (x, y, t) as plain floats and a flag: the executive checks every control
        # step, and compiled, an Optional tuple would be a boxed Python object.
        self._has_base = False
        self._bx = self._by = self._bt = 0.0

    def check(self, x_m: float, y_m: float, t_s: float) -> bool:
        """Return False once progress has stalled for longer than the allowance."""
        if not self._has_base:
            self._has_base = True
            self._bx, self._by, self._bt = x_m, y_m, t_s
            return True
        dx, dy = x_m - self._bx, y_m - self._by
        if dx * dx + dy * dy > self._r2:
            self._bx, self._by, self._bt = x_m, y_m, t_s
            return True
        return t_s - self._bt <= self.time_allowance_s

    def reset(self) -> None:
        """Forget the baseline."""
        self._has_base = False

    @property
    def baseline_t_s(self) -> float | None:
        """Time the current baseline was taken, or None."""
        return self._bt if self._has_base else None


CHECKERS = {"displacement": DisplacementProgressChecker}


def make_checker(name: str, radius_m: float, time_allowance_s: float) -> ProgressChecker:
    """Build a progress checker by strategy name."""
    try:
        cls = CHECKERS[name]
    except KeyError:
        raise ValueError(f"unknown progress checker {name!r}; known: {sorted(CHECKERS)}") from None
    return cls(radius_m, time_allowance_s)
