"""The default orienteering solver: PyVRP's iterated local search with optional, prized clients.

One vehicle leaves the start depot and returns to the end depot; every other node is an optional
client whose prize is lost when it is left out; the budget is the vehicle's shift duration
(travel plus service). PyVRP works in integers, so costs are scaled to 1e7 steps per budget and
rounded to the nearest step, and the shift is longer than the budget by one step per node (the
most the rounding can take off a route). Rounding up instead would guarantee the budget but
refuse a route that fills it exactly (5 + 1 + 5 = 11 is 10,000,001 steps of 11); here such a
route stays in, and the rare route the slack lets over the budget (by at most N steps, N * 1e-7
of it) is cut back by the caller, which checks every route in float. Distance is only a
tie-breaker, weighted so that the whole budget's worth of it is cheaper than the smallest prize:
the search never gives up a prize to drive less.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from weed_core.planner.orienteering import OrienteeringProblem

DURATION_STEPS = 10**7  # integer steps per budget
PRIZE_STEPS = 10**6  # integer steps of the largest prize: smaller ones keep 6 digits
NO_IMPROVEMENT = 1_000  # iterations without a better solution: all 29 classic instances optimal


class PyVRPSolver:
    """PyVRP prize-collecting search (the default)."""

    name = "pyvrp"
    description = "PyVRP iterated local search: optional clients with prizes, budget as shift"

    def solve(self, problem: OrienteeringProblem, *, seed: int, time_limit_s: float) -> list[int]:
        """Return node indices from start to end; see the module docstring for the model."""
        import pyvrp
        from pyvrp.stop import MaxRuntime, MultipleCriteria, NoImprovement

        s, e = problem.start, problem.end
        n = problem.size
        depots = [s] if e == s else [s, e]
        clients = [i for i in range(n) if i not in depots]
        order = np.asarray(depots + clients, dtype=np.intp)
        budget = problem.budget
        if budget <= 0:
            return [s, e]
        scale = DURATION_STEPS / budget
        # Costs beyond the budget are all equally useless: capping them keeps int64 far away.
        cost = np.minimum(problem.cost[np.ix_(order, order)], 2.0 * budget)
        duration = np.rint(cost * scale).astype(np.int64)
        np.fill_diagonal(duration, 0)
        service = np.rint(np.minimum(problem.service[order], 2.0 * budget) * scale)
        prize = problem.prize[order]
        prize_int = np.maximum(np.rint(prize / prize.max() * PRIZE_STEPS), 1).astype(np.int64)
        weight = max(int(prize_int[len(depots) :].min()) // 2, 0)
        distance = np.rint(cost / budget * weight).astype(np.int64)
        np.fill_diagonal(distance, 0)
        # A depot's own service (normally 0) cannot be set in PyVRP: take it off the shift.
        shift = DURATION_STEPS + len(order) - int(service[: len(depots)].sum())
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
        stop = MultipleCriteria([MaxRuntime(time_limit_s), NoImprovement(NO_IMPROVEMENT)])
        result = pyvrp.solve(data, stop=stop, seed=seed, display=False, collect_stats=False)
        visits: list[int] = []
        if result.best.is_feasible():
            for r in result.best.routes():
                visits += [int(order[len(depots) + a.idx]) for a in r if a.is_client()]
        return [s, *visits, e]
