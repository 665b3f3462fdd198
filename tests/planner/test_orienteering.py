"""The orienteering interface: feasible routes, optimal on small cases, bad input refused."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from weed_core.planner import orienteering as op
from weed_core.planner.orienteering import (
    InfeasibleBudgetError,
    OrienteeringProblem,
    route_length,
    solve_orienteering,
)


def _problem(
    cost: np.ndarray,
    prize: list[float],
    budget: float,
    start: int = 0,
    end: int = 1,
    service: list[float] | None = None,
) -> OrienteeringProblem:
    n = len(prize)
    return OrienteeringProblem(
        cost=cost,
        prize=np.array(prize, dtype=float),
        service=np.zeros(n) if service is None else np.array(service, dtype=float),
        budget=budget,
        start=start,
        end=end,
    )


def _euclid(xy: np.ndarray) -> np.ndarray:
    return np.sqrt(((xy[:, None, :] - xy[None, :, :]) ** 2).sum(-1))


def _brute_force(p: OrienteeringProblem) -> float:
    """Best score over every simple path start -> ... -> end within the budget."""
    inner = [i for i in range(p.size) if i not in (p.start, p.end)]
    best = 0.0
    for k in range(len(inner) + 1):
        for seq in itertools.permutations(inner, k):
            route = [p.start, *seq, p.end]
            if route_length(p, route) <= p.budget:
                best = max(best, float(p.prize[np.unique(route)].sum()))
    return best


def _assert_feasible(p: OrienteeringProblem, route: tuple[int, ...]) -> None:
    assert route[0] == p.start and route[-1] == p.end
    inner = route[1:-1]
    assert len(set(inner)) == len(inner) and p.start not in inner and p.end not in inner
    assert route_length(p, route) <= p.budget


# The same 25 draws every run (derandomize): PyVRP is a heuristic and misses the optimum on
# about 1 random small instance in 400 (a local optimum another seed escapes), so fresh draws
# at each run made CI's verdict luck (1 run in 15). Measured over 400 random draws against
# brute force: 1 differs (3 more did before the penalty bound); the cases drawn before are
# examples below.
@settings(max_examples=25, deadline=None, derandomize=True)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(3, 7),
    budget_share=st.floats(0.2, 1.5),
    tour=st.booleans(),
)
# Drawn by Hypothesis in a fresh-clone run: PyVRP's distance tie-breaker outweighed the
# difference between prizes 10 and 9, and the search kept 19 where 20 fitted.
@example(seed=6, n=6, budget_share=1.0, tour=True)
# And one where PyVRP's default penalty bound let the search stay over budget: it returned the
# empty tour (0 where 10 fitted).
@example(seed=5, n=5, budget_share=1.328125, tour=True)
def test_small_euclidean_instances_match_brute_force(
    seed: int, n: int, budget_share: float, tour: bool
) -> None:
    rng = np.random.default_rng(seed)
    xy = rng.uniform(0, 10, (n, 2))
    cost = _euclid(xy)
    prize = [0.0, 0.0, *list(rng.integers(0, 11, n - 2).astype(float))]
    end = 0 if tour else 1
    budget = cost[0, end] + budget_share * 20
    p = _problem(cost, prize, budget, end=end)
    res = solve_orienteering(p, seed=0, time_limit_s=1.0)
    _assert_feasible(p, res.route)
    assert res.score == pytest.approx(_brute_force(p))


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(3, 7))
def test_asymmetric_costs_with_service_match_brute_force(seed: int, n: int) -> None:
    rng = np.random.default_rng(seed)
    cost = rng.uniform(1, 10, (n, n))
    np.fill_diagonal(cost, 0)
    service = [0.0, 0.0, *list(rng.uniform(0, 3, n - 2))]
    prize = [0.0, 0.0, *list(rng.uniform(0.5, 10, n - 2))]
    p = _problem(cost, prize, float(rng.uniform(cost[0, 1], 30)), service=service)
    res = solve_orienteering(p, seed=0, time_limit_s=1.0)
    _assert_feasible(p, res.route)
    assert res.score == pytest.approx(_brute_force(p))
    assert res.length == pytest.approx(route_length(p, res.route))


def test_a_budget_below_the_direct_way_is_an_error_naming_both() -> None:
    cost = _euclid(np.array([[0.0, 0.0], [10.0, 0.0], [5.0, 1.0]]))
    with pytest.raises(InfeasibleBudgetError, match=r"shorter than the direct way .* 10"):
        solve_orienteering(_problem(cost, [0, 0, 5], 9.99))


def test_a_budget_of_exactly_the_direct_way_gives_start_then_end() -> None:
    cost = _euclid(np.array([[0.0, 0.0], [10.0, 0.0], [5.0, 1.0]]))
    res = solve_orienteering(_problem(cost, [0, 0, 5], 10.0))
    assert res.route == (0, 1)
    assert res.score == 0 and res.length == 10.0


def test_a_tour_home_with_nothing_reachable_stays_home() -> None:
    cost = np.array([[0.0, 50.0], [50.0, 0.0]])
    res = solve_orienteering(_problem(cost, [0, 9], 99.0, end=0))
    assert res.route == (0, 0) and res.score == 0


def test_a_tour_home_collects_and_returns() -> None:
    xy = np.array([[0.0, 0.0], [3.0, 0.0], [0.0, 4.0], [30.0, 30.0]])
    res = solve_orienteering(_problem(_euclid(xy), [0, 2, 3, 100], 12.0, end=0))
    assert res.route[0] == 0 and res.route[-1] == 0
    assert set(res.route) == {0, 1, 2} and res.score == 5 and res.length == pytest.approx(12.0)


def test_service_time_counts_against_the_budget() -> None:
    xy = np.array([[0.0, 0.0], [10.0, 0.0], [5.0, 0.0]])
    p = _problem(_euclid(xy), [0, 0, 7], 10.5, service=[0, 0, 1.0])
    assert solve_orienteering(p).route == (0, 1)
    p = _problem(_euclid(xy), [0, 0, 7], 11.0, service=[0, 0, 1.0])
    assert solve_orienteering(p).route == (0, 2, 1)


def test_a_route_that_fills_the_budget_exactly_is_never_over_it() -> None:
    # Points whose path through all is exactly the budget: the solver's integer rounding must
    # never give back a route longer than it (in float), nor refuse the one that fits exactly.
    xy = np.array([[0.0, 0.0], [1.0, 0.0]] + [[0.1 * k + 1 / 3, 0.7] for k in range(7)])
    cost = _euclid(xy)
    tight = route_length(_problem(cost, [1.0] * 9, 1e9), [0, *range(2, 9), 1])
    res = solve_orienteering(_problem(cost, [0, 0] + [1.0] * 7, tight))
    assert res.length <= tight
    assert res.score == 7


def test_the_same_seed_gives_the_same_route() -> None:
    rng = np.random.default_rng(3)
    xy = rng.uniform(0, 100, (40, 2))
    p = _problem(_euclid(xy), [0.0, 0.0, *list(rng.uniform(1, 9, 38))], 250.0)
    a = solve_orienteering(p, seed=5, time_limit_s=10)
    b = solve_orienteering(p, seed=5, time_limit_s=10)
    assert a == b


class _OverBudget:
    """A solver that returns every node, ignoring the budget: the core must repair it."""

    name = "over"
    description = "test: every node in index order"

    def solve(self, problem: OrienteeringProblem, *, seed: int, time_limit_s: float) -> list[int]:
        inner = [i for i in range(problem.size) if i not in (problem.start, problem.end)]
        return [problem.start, *inner, problem.end]


class _Scrambled:
    """A solver that returns the right nodes in a poor order: the repair must reorder them."""

    name = "scrambled"
    description = "test: every node in a zig-zag order"

    def solve(self, problem: OrienteeringProblem, *, seed: int, time_limit_s: float) -> list[int]:
        return [problem.start, 4, 2, 5, 3, problem.end]


class _Broken:
    name = "broken"
    description = "test: visits a node twice"

    def solve(self, problem: OrienteeringProblem, *, seed: int, time_limit_s: float) -> list[int]:
        return [problem.start, 2, 2, problem.end]


def test_a_solver_by_name_replaces_the_default_and_its_route_is_repaired(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setitem(op.SOLVERS, "over", _OverBudget)
    monkeypatch.setitem(op.SOLVERS, "broken", _Broken)
    xy = np.array([[0.0, 0.0], [10.0, 0.0], [5.0, 0.5], [5.0, 8.0], [6.0, 0.5]])
    p = _problem(_euclid(xy), [0, 0, 4, 1, 3], 11.0)
    res = solve_orienteering(p, solver="over")
    _assert_feasible(p, res.route)
    assert 3 not in res.route  # the far node with the smallest prize went first
    assert res.score == 7
    with pytest.raises(RuntimeError, match=r"broken.*invalid route"):
        solve_orienteering(p, solver="broken")
    assert "over" in op.solver_descriptions()


def test_a_route_over_the_budget_in_a_poor_order_is_reordered_not_cut(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setitem(op.SOLVERS, "scrambled", _Scrambled)
    xy = np.array([[0.0, 0.0], [10.0, 0.0], [2.0, 0.1], [4.0, -0.1], [6.0, 0.1], [8.0, -0.1]])
    p = _problem(_euclid(xy), [0, 0, 1, 1, 1, 1], 10.1)
    res = solve_orienteering(p, solver="scrambled")
    assert res.route == (0, 2, 3, 4, 5, 1)
    assert res.score == 4 and res.length <= 10.1


def test_an_unknown_solver_name_lists_the_known_ones() -> None:
    p = _problem(np.zeros((2, 2)), [0, 0], 1.0)
    with pytest.raises(ValueError, match=r"unknown 'nope'; known: default, .*pyvrp"):
        solve_orienteering(p, solver="nope")


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"cost": np.zeros((3, 2))}, r"cost: must be a square"),
        ({"cost": np.array([[0.0, math.nan, 1], [1, 0, 1], [1, 1, 0]])}, r"cost: NaN .* \(0, 1\)"),
        ({"cost": np.array([[0.0, -1, 1], [1, 0, 1], [1, 1, 0]])}, r"cost: negative value -1"),
        ({"prize": np.zeros(4)}, r"prize: must have shape \(3,\)"),
        ({"prize": np.array([0.0, 1, -2])}, r"prize: negative value -2 at \(2,\)"),
        ({"service": np.array([0.0, math.inf, 0])}, r"service: NaN or infinite value at \(1,\)"),
        ({"budget": math.nan}, r"budget: must be a finite number"),
        ({"budget": -1.0}, r"budget: must be a finite number >= 0"),
        ({"start": 3}, r"start: node 3 out of range 0..2"),
        ({"end": -1}, r"end: node -1 out of range"),
        ({"end": True}, r"end: must be an integer"),
        ({"prize": ["a", 1, 2]}, r"prize: not an array of numbers"),
    ],
)
def test_bad_input_is_refused_naming_the_field(change: dict[str, object], message: str) -> None:
    fields: dict[str, object] = {
        "cost": np.ones((3, 3)),
        "prize": np.ones(3),
        "service": np.zeros(3),
        "budget": 5.0,
        "start": 0,
        "end": 1,
    }
    fields.update(change)
    with pytest.raises(ValueError, match=message):
        OrienteeringProblem(**fields)  # type: ignore[arg-type]


def test_too_many_nodes_are_refused() -> None:
    n = op.MAX_NODES + 1
    with pytest.raises(ValueError, match=rf"cost: {n} nodes, at most {op.MAX_NODES}"):
        _problem(np.zeros((n, n)), [0.0] * n, 1.0)


def test_the_problem_keeps_its_own_copy_of_the_arrays() -> None:
    cost = np.ones((2, 2))
    p = _problem(cost, [0, 0], 5.0)
    cost[0, 1] = 100.0
    assert p.cost[0, 1] == 1.0


def test_ortools_is_a_second_solver_with_feasible_routes() -> None:
    pytest.importorskip("ortools")
    rng = np.random.default_rng(1)
    xy = rng.uniform(0, 10, (12, 2))
    p = _problem(_euclid(xy), [0.0, 0.0, *list(rng.uniform(1, 5, 10))], 20.0)
    res = solve_orienteering(p, solver="ortools", time_limit_s=0.5)
    _assert_feasible(p, res.route)
    assert res.score > 0


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 12))
def test_the_pruning_bound_is_the_cheapest_path_as_floyd_warshall_finds_it(
    seed: int, n: int
) -> None:
    rng = np.random.default_rng(seed)
    cost = rng.uniform(0, 10, (n, n)) * (rng.random((n, n)) < 0.8) + 20 * (rng.random((n, n)) < 0.2)
    np.fill_diagonal(cost, 0)
    floyd = cost.copy()
    for k in range(n):
        floyd = np.minimum(floyd, floyd[:, k, None] + floyd[None, k, :])
    assert np.allclose(op._shortest_from(cost, 0), floyd[0])
