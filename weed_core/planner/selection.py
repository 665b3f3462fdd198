"""What to choose: the scan points and their order, as an orienteering problem.

Nodes are home (0), the end (1, or home again when the plan ends where it starts) and the
candidate scan points; travel costs are the obstacle-free shortest legs' times (the mission
estimate's trapezoidal legs), the service at a scan point is its scan's duration, the prize its
marginal value (:mod:`.candidates`) and the budget the time budget less the reserve. The
solver (:mod:`.orienteering`) sits behind ``solve_orienteering``; after it, scans whose cells
the rest of the route already covers are dropped (with shortest-path costs that never makes the
route longer), so the plan does not spend scan time on nothing.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from weed_core.planner.candidates import Candidates, Cells, covered_value
from weed_core.planner.orienteering import OrienteeringProblem, solve_orienteering

F64 = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Selection:
    """A chosen route over terminals: ``route`` indices (home first, end last), its time and
    value. ``scans`` are the candidate indices visited, in order."""

    route: tuple[int, ...]
    scans: tuple[int, ...]
    time_s: float
    value: float


def route_time_s(cost: F64, service: F64, route: tuple[int, ...]) -> float:
    """Return the time of a route over terminals: legs plus service at each node."""
    legs = sum(float(cost[a, b]) for a, b in itertools.pairwise(route))
    return legs + float(sum(service[k] for k in route))


def select_scans(
    cost: F64,
    candidates: Candidates,
    cells: Cells,
    scan_s: float,
    budget_s: float,
    end_is_home: bool,
    *,
    seed: int,
    time_limit_s: float,
    solver: str = "default",
) -> Selection:
    """Solve the orienteering problem over home, end and the candidates, then prune."""
    first = 1 if end_is_home else 2  # terminal index of the first candidate
    n = len(cost)
    prize = np.zeros(n)
    prize[first:] = candidates.prize
    service = np.zeros(n)
    service[first:] = scan_s
    # unreachable pairs: a cost no budget covers, so the solver never picks them
    finite = np.where(np.isfinite(cost), cost, 10.0 * budget_s + 1e6)
    problem = OrienteeringProblem(
        cost=np.ascontiguousarray(finite, dtype=np.float64),
        prize=prize,
        service=service,
        budget=float(budget_s),
        start=0,
        end=0 if end_is_home else 1,
    )
    result = solve_orienteering(problem, seed=seed, time_limit_s=time_limit_s, solver=solver)
    route = tuple(int(k) for k in result.route)
    if not route or route[0] != problem.start:
        route = (problem.start, *route)
    if len(route) == 1 or route[-1] != problem.end:
        route = (*route, problem.end)  # a closed tour may be given without its last node
    if route_time_s(finite, service, route) > budget_s * (1 + 1e-9):
        route = (0,) if end_is_home else (0, 1)  # a solver that broke the budget: nothing
    route = _prune(route, first, candidates, cells)
    scans = tuple(k - first for k in route if k >= first)
    value = covered_value(cells, [candidates.covers[s] for s in scans])
    return Selection(route, scans, route_time_s(finite, service, route), value)


def _prune(
    route: tuple[int, ...], first: int, candidates: Candidates, cells: Cells
) -> tuple[int, ...]:
    """Drop visited scans that add no value given the rest of the route (latest first)."""
    visited = [k for k in route if k >= first]
    for k in reversed(visited):
        others = [candidates.covers[j - first] for j in visited if j != k]
        if not others:
            break
        mine = covered_value(cells, [*others, candidates.covers[k - first]])
        if mine - covered_value(cells, others) <= 1e-12:
            visited.remove(k)
    keep = set(visited)
    return tuple(k for k in route if k < first or k in keep)
