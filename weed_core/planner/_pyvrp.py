"""The default orienteering solver: PyVRP's iterated local search with optional, prized clients.

One vehicle leaves the start depot and returns to the end depot; every other node is an optional
client whose prize is lost when it is left out; the budget is the vehicle's shift duration
(travel plus service). PyVRP works in integers, so costs are scaled to 1e7 steps per budget and
rounded to the nearest step, and the shift is a few steps longer than the budget. Rounding up
instead would guarantee the budget but refuse a route that fills it exactly (5 + 1 + 5 = 11 is
10,000,001 steps of 11). The slack is three standard deviations of the rounding error a route
through every node can gather (each step's error uniform in +-0.5), so an exact fit stays in;
a route the slack lets over the budget (by a few 1e-7 of it) is reordered or cut back by the
caller, which checks every route in float. The slack is kept that small because the search
ends at the budget's edge: a slack of one step per node let 2 of 4 searches of a 300-node tour
end 0.04 s over, each then losing a node.

Distance is only a tie-breaker: prizes are rounded to ``PRIZE_STEPS`` of the largest and each
step is worth ``TIE_STEPS`` units, while a whole budget's worth of travel is worth
``DISTANCE_STEPS`` units, fewer than one prize step even with every arc's rounding, so the
search never gives up any prize, however small the difference, to drive less. (It was weighted
below the smallest *prize* before, which let it trade a prize of 10 for one of 9 to save 28 % of
the budget: 19 where 20 fitted, on a 3-client instance a Hypothesis test drew.)
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from weed_core.planner.orienteering import OrienteeringProblem

DURATION_STEPS = 10**7  # integer steps per budget
PRIZE_STEPS = 10**6  # integer steps of the largest prize: smaller ones keep 6 digits
DISTANCE_STEPS = 1000  # objective units of a whole budget's travel: the tie-breaker
# Iterations without a better solution before the search stops early: 1000 finds all 29 classic
# instances' best-known scores (21-32 nodes); a 400-node one still improves after 1000 (it
# stopped at 1.5 s with 242.6 where the full 2 s gave 254), hence the share per node.
NO_IMPROVEMENT = 1_000
NO_IMPROVEMENT_PER_NODE = 20
# The most a unit of excess duration may cost while the search steers back to feasible
# routes. PyVRP's default (1e5) is far below one prize (PRIZE_STEPS x the tie steps, about 2e9):
# a route a little over the budget then paid more than its penalty, the search stayed
# infeasible and the best feasible route found was the empty one (0 where 10 fitted, a
# 5-node tour Hypothesis drew). 1e7 steers back within a few hundred duration steps (1e-7 of
# the budget each); times the longest route's duration (n x 2e7) it stays far inside int64.
MAX_PENALTY = 1e7


class PyVRPSolver:
    """PyVRP prize-collecting search (the default)."""

    name = "pyvrp"
    description = "PyVRP iterated local search: optional clients with prizes, budget as shift"

    def solve(self, problem: OrienteeringProblem, *, seed: int, time_limit_s: float) -> list[int]:
        """Return node indices from start to end; see the module docstring for the model."""
        import pyvrp
        from pyvrp.stop import MaxRuntime, MultipleCriteria, NoImprovement

        s, e = problem.start, problem.end
        if problem.budget <= 0:
            return [s, e]
        data, order, n_depots = build_data(problem)
        patience = max(NO_IMPROVEMENT, NO_IMPROVEMENT_PER_NODE * problem.size)
        stop = MultipleCriteria([MaxRuntime(time_limit_s), NoImprovement(patience)])
        params = pyvrp.SolveParams(penalty=pyvrp.PenaltyParams(max_penalty=MAX_PENALTY))
        result = pyvrp.solve(
            data, stop=stop, seed=seed, display=False, collect_stats=False, params=params
        )
        visits: list[int] = []
        if result.best.is_feasible():
            for r in result.best.routes():
                visits += [int(order[n_depots + a.idx]) for a in r if a.is_client()]
        return [s, *visits, e]


def build_data(problem: OrienteeringProblem) -> tuple[Any, NDArray[np.intp], int]:
    """Return PyVRP's problem data, the node of each of its locations, and the depot count."""
    import pyvrp

    s, e = problem.start, problem.end
    depots = [s] if e == s else [s, e]
    clients = [i for i in range(problem.size) if i not in depots]
    order = np.asarray(depots + clients, dtype=np.intp)
    budget = problem.budget
    scale = DURATION_STEPS / budget
    # Costs beyond the budget are all equally useless: capping them keeps int64 far away.
    cost = np.minimum(problem.cost[np.ix_(order, order)], 2.0 * budget)
    duration = np.rint(cost * scale).astype(np.int64)
    np.fill_diagonal(duration, 0)
    service = np.rint(np.minimum(problem.service[order], 2.0 * budget) * scale)
    # Scaled by the largest client prize: a depot's prize is collected anyway.
    prize = problem.prize[order]
    top = float(prize[len(depots) :].max())
    # One prize step outweighs the whole budget's travel plus each arc's rounding (< 1/2).
    tie_steps = 2 * DISTANCE_STEPS + len(order)
    steps = np.maximum(np.rint(prize / top * PRIZE_STEPS), 1).astype(np.int64)
    prize_int = steps * tie_steps
    distance = np.rint(cost / budget * DISTANCE_STEPS).astype(np.int64)
    np.fill_diagonal(distance, 0)
    # A depot's own service (normally 0) cannot be set in PyVRP: take it off the shift.
    slack = 1 + math.ceil(3.0 * math.sqrt((2 * len(order) + 1) / 12.0))
    shift = DURATION_STEPS + slack - int(service[: len(depots)].sum())
    data = pyvrp.ProblemData(
        locations=[pyvrp.Location(x=0, y=0) for _ in order],
        clients=[
            pyvrp.Client(
                location=k,
                service_duration=int(service[k]),
                prize=int(prize_int[k]),
                required=False,
            )
            for k in range(len(depots), len(order))
        ],
        depots=[pyvrp.Depot(location=k) for k in range(len(depots))],
        vehicle_types=[
            pyvrp.VehicleType(
                num_available=1,
                start_depot=0,
                end_depot=len(depots) - 1,
                shift_duration=max(shift, 0),
                unit_distance_cost=1,
            )
        ],
        # PyVRP's stubs spell the matrix type ndarray[int]: an int64 array is what it takes.
        distance_matrices=[distance],  # type: ignore[list-item]
        duration_matrices=[duration],  # type: ignore[list-item]
    )
    return data, order, len(depots)
