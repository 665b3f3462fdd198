"""An alternative orienteering solver: OR-Tools routing with drop penalties (for comparison).

Each node but start and end sits in its own disjunction whose penalty is its prize; a cost
dimension (travel plus the service of the node left) is capped at the budget; guided local
search. Measured weaker than PyVRP on the classic instances (see ``orienteering``); kept so the
comparison can be re-run (``bench/bench_orienteering.py --solver ortools``). OR-Tools is an
optional install (``pip install ortools``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from weed_core.planner.orienteering import OrienteeringProblem

DURATION_STEPS = 10**7
PRIZE_STEPS = 10**6


class ORToolsSolver:
    """OR-Tools routing with disjunction penalties and guided local search."""

    name = "ortools"
    description = (
        "OR-Tools routing: drop penalties, budget as a capped dimension, guided local search"
    )

    def solve(self, problem: OrienteeringProblem, *, seed: int, time_limit_s: float) -> list[int]:
        """Return node indices from start to end (``seed`` is unused: the search is determined)."""
        try:
            from ortools.constraint_solver import pywrapcp, routing_enums_pb2
        except ImportError as exc:
            raise ValueError(
                "solver 'ortools': OR-Tools is not installed (pip install ortools)"
            ) from exc
        s, e = problem.start, problem.end
        if problem.budget <= 0:
            return [s, e]
        scale = DURATION_STEPS / problem.budget
        cost = np.minimum(problem.cost, 2.0 * problem.budget)
        service = np.minimum(problem.service, 2.0 * problem.budget)
        # Leaving node i costs the travel plus i's service: the dimension then sums both.
        step = np.rint((cost + service[:, None]) * scale).astype(np.int64)
        weight = np.rint(cost / problem.budget * 1000).astype(np.int64)
        prize = np.rint(problem.prize / max(problem.prize.max(), 1e-300) * PRIZE_STEPS)
        manager = pywrapcp.RoutingIndexManager(problem.size, 1, [s], [e])
        model = pywrapcp.RoutingModel(manager)

        def along(i: int, j: int) -> int:
            return int(step[manager.IndexToNode(i), manager.IndexToNode(j)])

        def tie(i: int, j: int) -> int:
            return int(weight[manager.IndexToNode(i), manager.IndexToNode(j)])

        model.SetArcCostEvaluatorOfAllVehicles(model.RegisterTransitCallback(tie))
        model.AddDimension(model.RegisterTransitCallback(along), 0, DURATION_STEPS, True, "cost")
        for i in range(problem.size):
            if i not in (s, e):
                model.AddDisjunction([manager.NodeToIndex(i)], int(prize[i]) * 1000)
        params = pywrapcp.DefaultRoutingSearchParameters()
        params.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
        params.local_search_metaheuristic = (
            routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH
        )
        params.time_limit.FromMilliseconds(max(int(time_limit_s * 1000), 1))
        solution = model.SolveWithParameters(params)
        if solution is None:
            return [s, e]
        route, index = [], model.Start(0)
        while not model.IsEnd(index):
            route.append(manager.IndexToNode(index))
            index = solution.Value(model.NextVar(index))
        return [*route, e]
