"""What a plan gives back: options in, candidate plans out, their JSON (``weed plan --json``)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

from weed_core.mission.model import LatLon, Mission, SpeedProfile

ProgressFn = Callable[[float, str], None]  # (fraction done 0..1, what is being done)


class CancelFlag(Protocol):
    """Anything with ``is_set()`` (a ``threading.Event``): planning stops when it turns true."""

    def is_set(self) -> bool: ...


@dataclass(frozen=True)
class PlanOptions:
    """What the user chooses; None takes the mission's own value (survey, settings, route).

    ``budget_s``: the time budget (default ``settings.time_budget_s``); ``reserve_fraction``:
    its share left unused (default the survey's, 0.1); ``backups``: backup routes wanted;
    ``candidates``: candidate plans made (different reserves and solver seeds);
    ``scan_points``: candidate scan points offered to the solver; ``margin_m``: clearance kept
    beyond the robot's radius from known obstacles, no-go areas and the geofence;
    ``spacing_m``: corners closer than this are merged (default three GPS sigmas);
    ``corridor_m``: half-width of the primary's corridor that backups avoid.
    """

    target_class: str | None = None
    budget_s: float | None = None
    reserve_fraction: float | None = None
    backups: int = 2
    candidates: int = 3
    scan_points: int = 300
    seed: int = 0
    speed: SpeedProfile | None = None
    margin_m: float = 1.0
    spacing_m: float | None = None
    corridor_m: float = 25.0
    solver: str = "default"
    solver_time_s: float = 1.0


@dataclass(frozen=True)
class BackupInfo:
    """One generated backup: its route id, overlaps, why it exists.

    ``overlap`` (DESIGN): the share of the backup route's length inside the primary's corridor,
    the rest of the plan it follows after rejoining included; ``detour_overlap``: the share of
    its detour (leaving the primary to rejoining it) inside the corridor of the stretch it
    replaces (:mod:`weed_core.planner.backups`).
    """

    id: str
    overlap: float
    reason: str
    rejoins_at: int  # primary waypoint index (0-based) where the detour rejoins
    detour_m: float
    detour_overlap: float = 0.0


@dataclass(frozen=True)
class PlanCandidate:
    """One candidate plan: the mission to write and its figures.

    ``estimate_s`` is the mission estimate of the primary route (legs, accelerations, scans);
    ``value_covered`` the value of the cells its scans cover (each cell once); ``coverage``
    that over the total value. ``evaluation`` holds the campaign figures when evaluated
    (``success_rate``, ``success_ci95``, ``targets_identified_mean``, ``sim_time_p90_s``).
    """

    label: str
    reserve_fraction: float
    seed: int
    mission: Mission
    estimate_s: float
    scan_points: int
    waypoints: int
    value_covered: float
    coverage: float
    backups: tuple[BackupInfo, ...]
    notes: tuple[str, ...] = ()
    evaluation: dict[str, Any] | None = None

    def summary(self, chosen: bool) -> dict[str, Any]:
        """Return the candidate's entry of ``--json`` ``candidates``."""
        out: dict[str, Any] = {
            "label": self.label,
            "reserve_fraction": self.reserve_fraction,
            "seed": self.seed,
            "estimate_s": round(self.estimate_s, 1),
            "coverage": round(self.coverage, 4),
            "scan_points": self.scan_points,
        }
        if self.evaluation is not None:
            out.update(self.evaluation)
        out["chosen"] = chosen
        return out


@dataclass(frozen=True)
class PlanResult:
    """Candidate plans, which one is chosen, and what every plan was measured against.

    ``candidate_points`` are the candidate scan points offered to the solver (lat/lon, for the
    map); ``value_total`` the value of all interest cells; ``range_m`` the identification range
    of the target class; ``plan_time_s`` the wall time of planning (evaluation included).
    """

    candidates: tuple[PlanCandidate, ...]
    chosen: int
    budget_s: float
    value_total: float
    target_class: str
    range_m: float
    candidate_points: tuple[LatLon, ...]
    plan_time_s: float
    notes: tuple[str, ...] = field(default=())

    @property
    def best(self) -> PlanCandidate:
        """The chosen candidate."""
        return self.candidates[self.chosen]

    def summary(self) -> dict[str, Any]:
        """Return the ``weed plan --json`` object (DESIGN's keys, for the chosen candidate)."""
        best = self.best
        return {
            "estimate_s": round(best.estimate_s, 1),
            "budget_s": self.budget_s,
            "scan_points": best.scan_points,
            "value_covered": round(best.value_covered, 4),
            "value_total": round(self.value_total, 4),
            "coverage": round(best.coverage, 4),
            "waypoints": best.waypoints,
            "backups": [
                {
                    "id": b.id,
                    "overlap": round(b.overlap, 3),
                    "detour_overlap": round(b.detour_overlap, 3),
                }
                for b in best.backups
            ],
            "plan_time_s": round(self.plan_time_s, 2),
            "candidates": [c.summary(i == self.chosen) for i, c in enumerate(self.candidates)],
        }
