"""Choose which nodes to visit, and in what order, to collect the most prize within a budget.

The orienteering problem: from ``start`` to ``end``, visit a subset of nodes, each at most once,
so that the total prize is largest while travel plus service stays within the budget. The
planner poses its choice of scan points this way (cost in seconds); ``weed orienteer`` poses the
classic literature instances (cost in metres).

The search itself is a maintained solver behind the :class:`Solver` protocol, chosen by name
(:data:`SOLVERS`). Measured on the 29 Tsiligirides instances (sets 1 and 2, 21-32 points;
``python bench/bench_orienteering.py [--solver NAME]``, shared 2-core machine, 1 s limit each):

- PyVRP 0.14 (iterated local search, clients optional with a prize, the budget as the shift
  duration): every instance at its best-known score (mean and min 100 %, both sets), 0.67 s
  mean, 1.02 s max. On planner-sized tours with no published optimum (``--large 300``: 300
  nodes in a 2 km square at 1.5 m/s, 30 s scans, 3240 s), against the best of four 10 s
  searches, four seeds reach 0.86-0.93 at 1 s, 0.88-0.93 at 2 s and 0.94-0.99 at 5 s (load
  average 15-20 on the 2 cores): give it the time a plan can afford. Under that load a 1 s
  limit also cut one classic instance short (97.6 %; set 1 mean 99.6 %).
- OR-Tools 9.15 routing (a drop penalty per node, a cost dimension capped at the budget, guided
  local search): mean 91.2 %, min 61.5 % at the same 1 s; on a 400-node tour 189.5 at 2 s
  where PyVRP found 226-254 (seeds 0-2). Guided local search moves arcs well but rarely swaps
  a dropped node for a visited one under the hard cap; local-cheapest-insertion as the first
  solution did no better.

So PyVRP is the default; OR-Tools stays registered (``solver="ortools"``, an optional install)
so the comparison can be re-run. Whatever a solver returns is checked here in float against the
real budget and repaired by dropping nodes if integer scaling ever let it exceed it. PyVRP's
search stops after max(1000, 20 N) iterations without improvement or at the time limit, whichever
comes first: a search that converges first (the classic instances do) gives the same route for
the same seed whatever the machine's load; one cut by the time limit may not.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

MAX_TWO_OPT = 80  # longest route the repair reorders before dropping nodes
MAX_NODES = 2000  # dense (N, N) matrices: 2000 nodes are 32 MB of costs; the planner uses ~400


class InfeasibleBudgetError(ValueError):
    """The budget does not even cover the direct way from start to end."""


@dataclass(frozen=True)
class OrienteeringProblem:
    """An orienteering instance over N nodes, validated when built.

    Attributes
    ----------
    cost : (N, N) float64, >= 0, may be asymmetric
        Travel cost from node i to node j (seconds in the planner, metres in the classic
        instances); the diagonal is only used by a tour with no visits (``start == end``).
    prize : (N,) float64, >= 0
        Collected once when a node is on the route (start and end included).
    service : (N,) float64, >= 0
        Cost spent at a node when visited (scan time); normally 0 for start and end.
    budget : float, >= 0
        The route's travel plus service must not exceed it.
    start, end : int
        Node indices; ``end`` may equal ``start`` (a tour back home).
    """

    cost: NDArray[np.float64]
    prize: NDArray[np.float64]
    service: NDArray[np.float64]
    budget: float
    start: int
    end: int

    def __post_init__(self) -> None:
        cost = _array("cost", self.cost, 2)
        n = cost.shape[0]
        if cost.shape != (n, n) or n == 0:
            raise ValueError(f"cost: must be a square (N, N) matrix with N >= 1, got {cost.shape}")
        if n > MAX_NODES:
            raise ValueError(f"cost: {n} nodes, at most {MAX_NODES}")
        prize = _array("prize", self.prize, 1)
        service = _array("service", self.service, 1)
        for name, arr in (("prize", prize), ("service", service)):
            if arr.shape != (n,):
                raise ValueError(f"{name}: must have shape ({n},) like cost, got {arr.shape}")
        budget = float(self.budget)
        if not np.isfinite(budget) or budget < 0:
            raise ValueError(f"budget: must be a finite number >= 0, got {self.budget!r}")
        for name, idx in (("start", self.start), ("end", self.end)):
            if isinstance(idx, bool) or not isinstance(idx, int | np.integer):
                raise ValueError(f"{name}: must be an integer node index, got {idx!r}")
            if not 0 <= idx < n:
                raise ValueError(f"{name}: node {idx} out of range 0..{n - 1}")
        # Frozen: normalised copies replace the caller's arrays, so later edits cannot reach in.
        object.__setattr__(self, "cost", cost)
        object.__setattr__(self, "prize", prize)
        object.__setattr__(self, "service", service)
        object.__setattr__(self, "budget", budget)
        object.__setattr__(self, "start", int(self.start))
        object.__setattr__(self, "end", int(self.end))

    @property
    def size(self) -> int:
        """Number of nodes N."""
        return int(self.cost.shape[0])


@dataclass(frozen=True)
class OrienteeringResult:
    """A feasible route: node indices from start to end, its prize and its travel + service."""

    route: tuple[int, ...]
    score: float
    length: float


class Solver(Protocol):
    """A search strategy: a route from start to end within the budget, as good as it can."""

    name: str
    description: str

    def solve(self, problem: OrienteeringProblem, *, seed: int, time_limit_s: float) -> list[int]:
        """Return node indices from ``problem.start`` to ``problem.end`` (both included)."""
        ...


SOLVERS: dict[str, Callable[[], Solver]] = {}
DEFAULT_SOLVER = "pyvrp"


def register_solver(name: str, factory: Callable[[], Solver]) -> None:
    """Make a solver available by name (the factory is called lazily, on first use)."""
    SOLVERS[name] = factory


def solver_descriptions() -> dict[str, str]:
    """Map each registered solver's name to its one-line description."""
    return {name: factory().description for name, factory in sorted(SOLVERS.items())}


def route_length(problem: OrienteeringProblem, route: tuple[int, ...] | list[int]) -> float:
    """Return travel plus service of ``route`` in float (each node's service counted once)."""
    idx = np.asarray(route, dtype=np.intp)
    travel = float(problem.cost[idx[:-1], idx[1:]].sum()) if len(idx) > 1 else 0.0
    return travel + float(problem.service[np.unique(idx)].sum())


def route_score(problem: OrienteeringProblem, route: tuple[int, ...] | list[int]) -> float:
    """Return the prize of the distinct nodes of ``route``."""
    return float(problem.prize[np.unique(np.asarray(route, dtype=np.intp))].sum())


def solve_orienteering(
    problem: OrienteeringProblem,
    *,
    seed: int = 0,
    time_limit_s: float = 1.0,
    solver: str = "default",
) -> OrienteeringResult:
    """Return a route from start to end with the largest prize found within the budget.

    Raises :class:`InfeasibleBudgetError` (a ``ValueError``) when even start -> end does not fit,
    and ``ValueError`` for an unknown solver name or a time limit that is not positive.
    """
    name = DEFAULT_SOLVER if solver == "default" else solver
    if name not in SOLVERS:
        known = ", ".join(sorted(SOLVERS))
        raise ValueError(f"solver: unknown {solver!r}; known: default, {known}")
    if not np.isfinite(time_limit_s) or time_limit_s <= 0:
        raise ValueError(f"time_limit_s: must be > 0, got {time_limit_s!r}")
    s, e = problem.start, problem.end
    direct = [s, e]
    direct_len = route_length(problem, direct)
    if direct_len > problem.budget:
        raise InfeasibleBudgetError(
            f"budget {problem.budget:g} is shorter than the direct way from start (node {s}) "
            f"to end (node {e}), {direct_len:g}"
        )
    keep = _reachable(problem)
    if not keep:
        return _result(problem, direct)
    sub_nodes = [s] + ([e] if e != s else []) + keep
    sub = _subproblem(problem, sub_nodes)
    raw = SOLVERS[name]().solve(sub, seed=seed, time_limit_s=time_limit_s)
    route = [sub_nodes[i] for i in _checked_route(sub, raw, name)]
    return _result(problem, _repair(problem, route))


def _array(name: str, value: object, ndim: int) -> NDArray[np.float64]:
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: not an array of numbers ({exc})") from exc
    if arr.ndim != ndim:
        raise ValueError(f"{name}: must be {ndim}-dimensional, got shape {arr.shape}")
    bad = ~np.isfinite(arr)
    if bad.any():
        where = tuple(int(i) for i in np.argwhere(bad)[0])
        raise ValueError(f"{name}: NaN or infinite value at {where}")
    neg = arr < 0
    if neg.any():
        where = tuple(int(i) for i in np.argwhere(neg)[0])
        raise ValueError(f"{name}: negative value {arr[where]:g} at {where}")
    return arr


def _shortest_from(cost: NDArray[np.float64], source: int) -> NDArray[np.float64]:
    """Dense Dijkstra: cheapest cost from ``source`` to every node, O(N^2) in numpy steps."""
    n = cost.shape[0]
    dist = np.full(n, np.inf)
    dist[source] = 0.0
    left = np.ones(n, dtype=bool)
    for _ in range(n):
        u = int(np.argmin(np.where(left, dist, np.inf)))
        if not left[u] or not np.isfinite(dist[u]):
            break
        left[u] = False
        np.minimum(dist, dist[u] + cost[u], out=dist, where=left)
    return dist


def _reachable(problem: OrienteeringProblem) -> list[int]:
    """Nodes worth offering the solver: a prize, and start -> node -> end fits the budget.

    The bound uses cheapest paths, so a node reachable only through another is kept too.
    Zero-prize nodes are left out: with costs that are already cheapest paths (the planner's)
    passing through one never helps.
    """
    s, e = problem.start, problem.end
    to = _shortest_from(problem.cost, s)
    back = _shortest_from(problem.cost.T, e)
    fixed = problem.service[s] + (problem.service[e] if e != s else 0.0)
    need = to + back + problem.service + fixed
    ok = (problem.prize > 0) & (need <= problem.budget)
    ok[[s, e]] = False
    return [int(i) for i in np.flatnonzero(ok)]


def _subproblem(problem: OrienteeringProblem, nodes: list[int]) -> OrienteeringProblem:
    idx = np.asarray(nodes, dtype=np.intp)
    return OrienteeringProblem(
        cost=problem.cost[np.ix_(idx, idx)],
        prize=problem.prize[idx],
        service=problem.service[idx],
        budget=problem.budget,
        start=0,
        end=0 if problem.end == problem.start else 1,
    )


def _checked_route(problem: OrienteeringProblem, route: list[int], name: str) -> list[int]:
    """Return ``route`` if it is a start..end path without repeats; else raise RuntimeError."""
    s, e = problem.start, problem.end
    inner = route[1:-1]
    ok = (
        len(route) >= 2
        and route[0] == s
        and route[-1] == e
        and all(0 <= i < problem.size and i not in (s, e) for i in inner)
        and len(set(inner)) == len(inner)
    )
    if not ok:
        raise RuntimeError(f"solver {name!r} returned an invalid route {route}")
    return route


def _two_opt(problem: OrienteeringProblem, route: list[int]) -> list[int]:
    """Return the route with inner segments reversed while that shortens it (first improvement)."""
    best = route_length(problem, route)
    improved = True
    while improved:
        improved = False
        for i in range(1, len(route) - 2):
            for j in range(i + 1, len(route) - 1):
                cand = route[:i] + route[i : j + 1][::-1] + route[j + 1 :]
                length = route_length(problem, cand)
                if length < best - 1e-12:
                    route, best, improved = cand, length, True
    return route


def _repair(problem: OrienteeringProblem, route: list[int]) -> list[int]:
    """Make the route fit the real budget: reorder it, then drop the nodes cheapest to lose.

    Reordering comes first because a route a solver's integer rounding let over the budget is
    over by a few 1e-7 of it, which a shorter order of the same nodes often wins back. Routes of
    more than ``MAX_TWO_OPT`` nodes skip it (it is O(k^3) here); dropping is by prize per cost
    saved.
    """
    route = list(route)
    if route_length(problem, route) > problem.budget and len(route) <= MAX_TWO_OPT:
        route = _two_opt(problem, route)
    while len(route) > 2 and route_length(problem, route) > problem.budget:
        base = route_length(problem, route)
        best, best_ratio = -1, np.inf
        for k in range(1, len(route) - 1):
            saved = base - route_length(problem, route[:k] + route[k + 1 :])
            if saved > 0 and problem.prize[route[k]] / saved < best_ratio:
                best, best_ratio = k, problem.prize[route[k]] / saved
        if best < 0:  # no single removal shortens it (costs far from metric): go direct
            return [route[0], route[-1]]
        del route[best]
    return route


def _result(problem: OrienteeringProblem, route: list[int]) -> OrienteeringResult:
    return OrienteeringResult(
        route=tuple(route),
        score=route_score(problem, route),
        length=route_length(problem, route),
    )


def _register_builtin() -> None:
    from weed_core.planner import _ortools, _pyvrp

    register_solver("pyvrp", _pyvrp.PyVRPSolver)
    register_solver("ortools", _ortools.ORToolsSolver)


_register_builtin()
