"""Order a plan's steps for minimum robot time: motion plus tool changes (paper eq. 2).

``method``:

- ``"exact"``: a proven optimum. When precedences leave few feasible subsets, Held-Karp DP
  over them (:mod:`.exact`, reported as ``dp``); otherwise an integer program with lazy
  subtour and precedence cuts (:mod:`.ilp`, reported as ``ilp``), and the DP after all
  if that finds no proof in time and the DP's states fit the memory budget.
- ``"heuristic"``: nearest neighbour, a tool-keeping nearest neighbour and the plan's own
  order, each improved by precedence-safe or-opt and 2-opt, then iterated local search
  (:mod:`.heuristic`); keeps the best.
- ``"nn"``: nearest neighbour alone, the paper's baseline for large plans.
- ``"auto"``: the heuristic, then ``exact`` within a time and memory budget (1 s of
  integer programming, 21 M DP values); the heuristic's order when no proof fits.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, replace

from ..errors import InputError
from ..model.assembly import Assembly
from ..model.plan import Cost, Plan
from .cost import Instance, build_instance, order_cost, with_clearance
from .exact import MAX_EXACT_STEPS, count_feasible_subsets, lower_bound, solve_exact
from .heuristic import improve, nearest_neighbour
from .ilp import solve_ilp
from .robot import Robot

__all__ = ["METHODS", "Solution", "solve", "optimize"]

log = logging.getLogger(__name__)

METHODS = ("auto", "exact", "heuristic", "nn")

# The DP goes first when it would store at most this many values (about 150 ns each, so
# well under a second); above, the integer program.
_DP_FIRST_STATES = 3 << 20
# DP values (8 bytes each) the DP may store: beyond, `auto` keeps the heuristic order;
# an explicit `exact` may use twice as many (all 2^20 subsets of 20 unordered steps fit
# in the smaller budget, 168 MB).
_AUTO_STATES = 20 << 20
_EXACT_STATES = 2 * _AUTO_STATES
# HiGHS time over all cut rounds, s.
_AUTO_ILP_S = 1.0
_EXACT_ILP_S = 60.0


@dataclass(frozen=True, slots=True)
class Solution:
    """An order of an instance's steps and how it was found.

    Attributes
    ----------
    order : list of int
        Step indices (into ``instance.parts``).
    method : str
        ``dp`` or ``ilp`` (proven optimal), ``heuristic`` or ``nn``.
    optimal : bool
        True when proven optimal.
    lower_bound_s : float
        Lower bound on any feasible order's robot time (the optimum itself when optimal), s.
    solve_s : float
        Wall time of the solver, s.
    """

    order: list[int]
    method: str
    optimal: bool
    lower_bound_s: float
    solve_s: float


def solve(instance: Instance, method: str = "auto") -> Solution:
    """Order the steps of `instance` with `method` (one of :data:`METHODS`).

    Raises
    ------
    InputError
        For an unknown method, or ``exact`` on a plan too large to prove optimal.
    """
    if method not in METHODS:
        raise InputError(f"unknown optimisation method {method!r}; use one of {list(METHODS)}")
    t0 = time.perf_counter()
    n = instance.n
    if n <= 1:
        order = list(range(n))
        motion, change = order_cost(instance, order)
        return Solution(order, "dp", True, motion + change, time.perf_counter() - t0)
    if method == "exact" and n > MAX_EXACT_STEPS:
        raise InputError(f"exact optimisation handles at most {MAX_EXACT_STEPS} steps, the plan has {n}; "
                         "use method 'heuristic'")
    greedy = nearest_neighbour(instance)
    if method == "nn":
        return Solution(greedy, "nn", False, lower_bound(instance), time.perf_counter() - t0)
    starts = [greedy, nearest_neighbour(instance, keep_tool=True)]
    if n <= 100:  # the plan's own order is a poor start for large plans and costs a full search
        starts.append(list(range(n)))
    order = improve(instance, starts)
    if method == "heuristic" or n > MAX_EXACT_STEPS:
        return Solution(order, "heuristic", False, lower_bound(instance), time.perf_counter() - t0)
    exact = _prove(instance, order, explicit=method == "exact")
    if exact is None:
        if method == "exact":
            raise InputError(
                f"no proof of the optimum for the plan's {n} steps within the budget "
                f"({_EXACT_ILP_S:.0f} s of integer programming, {_EXACT_STATES} DP states); "
                "use method 'heuristic' (or 'auto')"
            )
        return Solution(order, "heuristic", False, lower_bound(instance), time.perf_counter() - t0)
    prover, best = exact
    motion, change = order_cost(instance, best)
    return Solution(best, prover, True, motion + change, time.perf_counter() - t0)


def _prove(instance: Instance, known: list[int], *, explicit: bool) -> tuple[str, list[int]] | None:
    """(``dp`` or ``ilp``, optimal order), or None when neither proves it within budget.

    The DP's work is its number of feasible subsets times n, known before it starts; the
    integer program is quick with few precedences and stalls with many. So: the DP when
    its subsets are few, else the integer program, else the DP when it fits the budget.
    """
    states = _EXACT_STATES if explicit else _AUTO_STATES
    if count_feasible_subsets(instance.before, _DP_FIRST_STATES // instance.n) * instance.n <= _DP_FIRST_STATES:
        return "dp", solve_exact(instance, known, max_states=states).order
    order = solve_ilp(instance, known, time_limit_s=_EXACT_ILP_S if explicit else _AUTO_ILP_S)
    if order is not None:
        return "ilp", order
    # counting costs about as much as the DP's bookkeeping, so only now count them all
    if count_feasible_subsets(instance.before, states // instance.n) * instance.n > states:
        return None
    result = solve_exact(instance, known, max_states=states)
    return None if result is None else ("dp", result.order)


def optimize(plan: Plan, assembly: Assembly | None = None, *, robot: Robot | None = None,
             method: str = "auto") -> Plan:
    """The plan with its steps reordered for minimum robot time, precedences kept.

    Parameters
    ----------
    plan : Plan
    assembly : Assembly, optional
        Grasp points are its part centroids, and every step's travel becomes the distance
        that clears the whole assembly (:func:`~glare.optimization.with_clearance`), which is
        valid in any order. Without it, ``Step.position`` and the planned distances are
        used, and the planned distances may fall short once parts the planner had removed
        stay in place longer (a warning is logged).
    robot : Robot, optional
        Cost model; defaults to the shipped ``robot.toml`` (:func:`~glare.optimization.default_robot`).
    method : {"auto", "exact", "heuristic", "nn"}

    Returns
    -------
    Plan
        Steps reordered and reindexed, each step's ``tool`` set to the tool this robot uses,
        ``cost`` filled (motion_s, tool_change_s, total_s, method, optimal, lower_bound_s) and
        ``timings.optimize_s`` set. A plan with `success` False is ordered the same way: its
        steps still are a valid partial disassembly.

    Raises
    ------
    InputError
        For an unknown method, a step without position (and no assembly), or ``exact``
        on a plan too large to prove.

    See also
    --------
    glare.optimization.sequence_cost : cost of a given order.

    Examples
    --------
    >>> from glare.model import Plan, Primitive, Step
    >>> twist = (Primitive("twist", axis=(0, 0, 1), turns=3), Primitive("put"))
    >>> steps = [Step(i, f"p{i}", 0, "free", (0, 0, 1), 10.0, position=(40 * i, 0, 0),
    ...               primitives=twist if i % 2 else ()) for i in range(4)]
    >>> plan = Plan("demo", "", tuple(s.part for s in steps), True, steps=tuple(steps))
    >>> best = optimize(plan)
    >>> [s.tool for s in best.steps], best.cost.method, best.cost.optimal
    (['gripper', 'gripper', 'screwdriver', 'screwdriver'], 'dp', True)
    """
    t0 = time.perf_counter()
    if assembly is not None:
        plan = with_clearance(plan, assembly)
    elif len(plan.steps) > 1:
        log.warning("optimising %r without its assembly: step distances stay those of the planned order and "
                    "may fall short in the new one; pass the assembly", plan.assembly_name)
    instance = build_instance(plan, assembly, robot)
    solution = solve(instance, method)
    motion, change = order_cost(instance, solution.order)
    cost = Cost(motion_s=motion, tool_change_s=change, total_s=motion + change, method=solution.method,
                optimal=solution.optimal, lower_bound_s=solution.lower_bound_s)
    tools = dict(zip(instance.parts, instance.tools))
    ordered = plan.reordered([instance.parts[i] for i in solution.order], cost=cost)
    steps = tuple(replace(s, tool=tools[s.part]) for s in ordered.steps)
    timings = replace(plan.timings, optimize_s=time.perf_counter() - t0)
    return replace(ordered, steps=steps, timings=timings)
