"""Exact methods against brute force; heuristics never break a precedence."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from glare.optimization import build_instance, improve, local_search, nearest_neighbour, order_cost, respects, solve
from glare.optimization.exact import count_feasible_subsets, lower_bound, solve_exact
from glare.optimization.ilp import solve_ilp
from glare.optimization.instances import random_plan


def _brute_force(instance):
    costs = [sum(order_cost(instance, o)) for o in itertools.permutations(range(instance.n))
             if respects(o, instance.before)]
    return min(costs), len(costs)


@pytest.mark.parametrize("seed, density", [(0, 0.0), (1, 0.2), (2, 0.4), (3, 0.0), (4, 0.3)])
def test_exact_methods_find_the_brute_force_optimum(seed, density):
    instance = build_instance(random_plan(7, seed=seed, edge_probability=density))
    optimum, feasible = _brute_force(instance)
    start = nearest_neighbour(instance)
    dp = solve_exact(instance, start)
    ilp = solve_ilp(instance, start)
    for order in (dp.order, ilp):
        assert respects(order, instance.before)
        assert sum(order_cost(instance, order)) == pytest.approx(optimum, abs=1e-9)
    exact = solve(instance, "exact")
    assert exact.optimal and exact.lower_bound_s == pytest.approx(optimum, abs=1e-9)
    assert lower_bound(instance) <= optimum + 1e-9
    if feasible > 1:  # the known start must not be returned when it is not optimal
        assert sum(order_cost(instance, start)) >= optimum - 1e-9


def test_hand_built_instance_with_known_optimum(plan_factory):
    # a gripper part far left, two screws far right and one gripper part next to them:
    # the optimum visits the left part first (the start tool is the gripper), then the
    # right gripper part, then both screws: one tool change.
    plan = plan_factory([("s1", 400, "screwdriver", ()), ("g1", -300, "gripper", ()),
                         ("s2", 420, "screwdriver", ()), ("g2", 380, "gripper", ())])
    instance = build_instance(plan)
    optimum, _ = _brute_force(instance)
    result = solve(instance, "exact")
    assert sum(order_cost(instance, result.order)) == pytest.approx(optimum)
    tools = [instance.tools[i] for i in result.order]
    assert tools == ["gripper", "gripper", "screwdriver", "screwdriver"]


def test_dp_budget_gives_up_cleanly():
    instance = build_instance(random_plan(12, seed=5, edge_probability=0.0))
    assert solve_exact(instance, nearest_neighbour(instance), max_states=100) is None


def test_count_feasible_subsets_of_two_chains():
    before = np.zeros((4, 4), dtype=bool)
    before[0, 1] = before[2, 3] = True
    assert count_feasible_subsets(before, 1000) == 9  # 3 prefixes of each chain


@settings(max_examples=40, deadline=None)
@given(n=st.integers(2, 30), seed=st.integers(0, 2**31 - 1), density=st.floats(0.0, 0.6))
def test_heuristics_never_break_a_precedence(n, seed, density):
    instance = build_instance(random_plan(n, seed=seed, edge_probability=density))
    greedy = nearest_neighbour(instance)
    assert sorted(greedy) == list(range(n)) and respects(greedy, instance.before)
    improved = local_search(instance, greedy)
    assert sorted(improved) == list(range(n)) and respects(improved, instance.before)
    assert sum(order_cost(instance, improved)) <= sum(order_cost(instance, greedy)) + 1e-9
    best = improve(instance, [greedy], kicks=3, seed=seed)
    assert respects(best, instance.before)
    assert sum(order_cost(instance, best)) <= sum(order_cost(instance, improved)) + 1e-9


@pytest.mark.parametrize("seed", range(3))
def test_heuristic_close_to_optimum(seed):
    instance = build_instance(random_plan(14, seed=seed, edge_probability=0.1))
    optimum = sum(order_cost(instance, solve(instance, "exact").order))
    heuristic = sum(order_cost(instance, solve(instance, "heuristic").order))
    assert optimum <= heuristic <= 1.02 * optimum
