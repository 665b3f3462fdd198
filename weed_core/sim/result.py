"""What a run returns: the summary of ``weed simulate --json`` and the outcome."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class RunResult:
    """The outcome of one run.

    ``summary`` is a JSON-ready dict with at least: status (completed|failed), reason,
    sim_time_s, wall_time_s, distance_m, waypoints_reached (route id -> count), route_switches
    (list of {t_s, from, to, reason}), targets_identified (list of {id, t_s, pose}),
    min_clearance_m, peak_driver_temp_c, derated_time_s.
    """

    summary: dict[str, Any]
    steps: int = 0
    events: int = 0
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def status(self) -> str:
        """completed or failed."""
        return str(self.summary["status"])

    @property
    def reason(self) -> str:
        """Why the run ended: completed, blocked, disabled, overheated, budget, cancelled."""
        return str(self.summary["reason"])
