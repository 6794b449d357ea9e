"""Exact sequencing: Held-Karp dynamic programming over precedence-feasible subsets.

State ``(S, i)``: the steps in S are done (S is closed under predecessors: every
predecessor of a member is a member) and i was the last. ``g(S ∪ {j}, j) = min_i g(S, i)
+ c(i, j)`` over the steps j whose predecessors are all in S. Only feasible subsets are
ever generated, so precedences shrink the search: a chain has n states, an antichain 2^n.

Two things keep it fast. The min-plus step is vectorised over all subsets of one size at
once. And states are pruned by bound: a state whose cost plus a lower bound on the rest
exceeds the cost of a known feasible order (the heuristic's) cannot lead to a better
order. The bound is the reduced-cost (row and column reduction) bound of the motion
matrix over the steps not yet done, plus one tool change for every tool still needed
beyond the current one. The result is optimal: either the DP finds an order cheaper than
the known one, or nothing beats the known one.

The bound prunes well when tool changes dominate, and little when all steps need one tool
and transfers are alike; then a state count of about 2^n * n remains, and
:mod:`.ilp` is the faster proof (see :func:`glare.optimization.solve`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .cost import Instance

__all__ = ["MAX_EXACT_STEPS", "ExactResult", "solve_exact", "lower_bound", "count_feasible_subsets"]

#: Subsets are int64 bit masks.
MAX_EXACT_STEPS = 62

# Slack on "cannot beat the known order" so float rounding never prunes the optimum (s).
_REL_SLACK = 1e-9

# Dense subset tables (a flag and an index per subset) are used up to this many steps;
# above, new subsets are deduplicated by sorting.
_DENSE_STEPS = 22


@dataclass(frozen=True, slots=True)
class ExactResult:
    """An optimal order, its transition time (s, service excluded) and the DP states visited."""

    order: list[int]
    transition_s: float
    states: int


@dataclass(frozen=True, slots=True)
class _Bound:
    into: np.ndarray        # (n,) column reduction v: cheapest motion into each step
    out: np.ndarray         # (n,) row reduction u: cheapest motion out of each step, less v
    end: float              # v of the end node
    tool_masks: np.ndarray  # (t,) int64: steps needing each tool
    tool_of: np.ndarray     # (n,) int: tool index of each step
    change_s: float         # one tool change


def _bound(instance: Instance) -> _Bound:
    """Reduced-cost duals of the motion matrix and the tool data for the bound.

    ``motion(k, j) >= u_k + v_j`` on every arc a feasible order can use, so the rest of a
    path from last step i through the set U to the end takes at least
    ``u_i + sum_{k in U} (u_k + v_k) + v_end`` in motion: each of those nodes is left
    once and each of U and the end is entered once.
    """
    n = instance.n
    motion = instance.motion_s
    can_precede = ~instance.before.T & ~np.eye(n, dtype=bool)  # [k, j]: k may come right before j
    into = np.where(can_precede, motion[:n, :n], np.inf)
    v = np.minimum(into.min(axis=0), np.where(instance.before.any(axis=0), np.inf, motion[n, :n]))
    can_end = ~instance.before.any(axis=1)
    v_end = float(motion[:n, n + 1][can_end].min())
    reduced = np.where(can_precede, motion[:n, :n] - v[None, :], np.inf)
    u = np.minimum(reduced.min(axis=1), np.where(can_end, motion[:n, n + 1] - v_end, np.inf))
    tools = sorted(set(instance.tools))
    tool_of = np.array([tools.index(t) for t in instance.tools], dtype=np.int64)
    bits = np.left_shift(1, np.arange(n, dtype=np.int64))
    tool_masks = np.array([bits[tool_of == t].sum() for t in range(len(tools))], dtype=np.int64)
    change = float(instance.change_s[:n, :n].max()) if n else 0.0
    return _Bound(v, np.maximum(u, 0.0), v_end, tool_masks, tool_of, change)


def _prune(values: np.ndarray, rest: np.ndarray, left: np.ndarray, bound: _Bound, limit: float) -> None:
    """Set to inf, in place, the states that cannot beat `limit`.

    Parameters
    ----------
    values : (m, n) float
        Cost so far of state (subset row, last step column).
    rest : (m,) float
        ``sum (u + v)`` over the steps not done, plus ``v_end`` (see :func:`_bound`).
    left : (m, t) int
        Steps not done per tool.
    """
    has = left > 0
    needed = has.sum(axis=1)[:, None] - has[:, bound.tool_of]  # tools left beyond the last step's
    values[values + (rest[:, None] + bound.out[None, :] + bound.change_s * needed) > limit] = np.inf


def lower_bound(instance: Instance) -> float:
    """A lower bound on the robot time of any feasible order (service included), s."""
    n = instance.n
    if n == 0:
        return 0.0
    bound = _bound(instance)
    changes = max(len(bound.tool_masks) - 1, 0)
    # from the start: every step entered and, but for the start node, left once
    return float(instance.service_s.sum() + (bound.into + bound.out).sum() + bound.end + bound.change_s * changes)


def count_feasible_subsets(before: np.ndarray, cap: int) -> int:
    """Number of predecessor-closed subsets of the steps (the DP's subsets), counted up to `cap`.

    Parameters
    ----------
    before : (n, n) bool
        Closed precedences, at most :data:`MAX_EXACT_STEPS` steps.
    cap : int
        Counting stops once the total exceeds it, or once one subset size alone has more
        than ``4 * cap`` candidate extensions (then it returns ``cap + 1``).

    Returns
    -------
    int
        The count, or a number above `cap`.

    Examples
    --------
    >>> import numpy as np
    >>> count_feasible_subsets(np.zeros((3, 3), bool), 100)   # no precedences: 2^3
    8
    >>> count_feasible_subsets(np.triu(np.ones((3, 3), bool), 1), 100)   # a chain
    4
    """
    n = len(before)
    bits = np.left_shift(1, np.arange(n, dtype=np.int64))
    preds = (before * bits[:, None]).sum(axis=0).astype(np.int64)
    masks, total = np.zeros(1, dtype=np.int64), 1
    for _ in range(n):
        ready = ((masks[:, None] & bits[None, :]) == 0) & ((preds[None, :] & ~masks[:, None]) == 0)
        rows, nxt = np.nonzero(ready)
        if len(rows) > 4 * cap:
            return cap + 1
        masks = np.unique(masks[rows] | bits[nxt])
        total += len(masks)
        if total > cap:
            break
    return total


def _path_cost(instance: Instance, order: Sequence[int]) -> float:
    n = instance.n
    path = np.concatenate([[n], np.asarray(order, dtype=np.int64), [n + 1]])
    return float(instance.transition_s[path[:-1], path[1:]].sum())


def solve_exact(instance: Instance, known: Sequence[int], *, max_states: int = 1 << 24) -> ExactResult | None:
    """Optimal order of `instance`, or None when the DP would store more than `max_states` values.

    Parameters
    ----------
    instance : Instance
        At most :data:`MAX_EXACT_STEPS` steps.
    known : sequence of int
        A feasible order; its cost prunes the search and it is returned when optimal.
    max_states : int
        Budget on stored DP values (8 bytes each, plus temporaries of one subset size).

    Returns
    -------
    ExactResult or None
    """
    n = instance.n
    if n > MAX_EXACT_STEPS:
        raise ValueError(f"exact sequencing takes at most {MAX_EXACT_STEPS} steps, got {n}")
    known = [int(x) for x in known]
    upper = _path_cost(instance, known)
    if n <= 1:
        return ExactResult(known, upper, n)
    limit = upper + _REL_SLACK * max(1.0, abs(upper))
    cost = instance.transition_s
    step_cost, start, end = cost[:n, :n], cost[n, :n], cost[:n, n + 1]
    bits = np.left_shift(1, np.arange(n, dtype=np.int64))
    preds = (instance.before * bits[:, None]).sum(axis=0).astype(np.int64)  # (n,) predecessor masks
    bound = _bound(instance)
    dense = n <= _DENSE_STEPS
    if dense:
        seen = np.zeros(1 << n, dtype=bool)
        where = np.zeros(1 << n, dtype=np.int64)

    first = np.flatnonzero(preds == 0)
    masks = bits[first]
    values = np.full((len(first), n), np.inf)
    values[np.arange(len(first)), first] = start[first]
    # carried per subset, so no bound needs the members of a mask
    rest = (bound.into + bound.out).sum() + bound.end - (bound.into + bound.out)[first]
    per_tool = np.eye(len(bound.tool_masks), dtype=np.int64)[bound.tool_of]  # (n, t) one-hot
    left = per_tool.sum(axis=0)[None, :] - per_tool[first]
    layers: list[tuple[np.ndarray, np.ndarray]] = []
    states = 0
    for _ in range(1, n):
        _prune(values, rest, left, bound, limit)
        alive = np.isfinite(values).any(axis=1)
        masks, values, rest, left = masks[alive], values[alive], rest[alive], left[alive]
        layers.append((masks, values))
        states += values.size
        if not len(masks):
            return ExactResult(known, upper, states)  # nothing can beat the known order
        if states > max_states:
            return None
        best = np.full(values.shape, np.inf)
        scratch = np.empty(values.shape)
        for i in np.flatnonzero(np.isfinite(values).any(axis=0)):
            np.add(values[:, i, None], step_cost[i][None, :], out=scratch)
            np.minimum(best, scratch, out=best)
        ready = ((masks[:, None] & bits[None, :]) == 0) & ((preds[None, :] & ~masks[:, None]) == 0)
        rows, nxt = np.nonzero(ready & np.isfinite(best))
        grown = masks[rows] | bits[nxt]
        if dense:
            seen[grown] = True
            masks = np.flatnonzero(seen).astype(np.int64)
            seen[masks] = False
            where[masks] = np.arange(len(masks))
            slot = where[grown]
        else:
            masks, slot = np.unique(grown, return_inverse=True)
        values = np.full((len(masks), n), np.inf)
        values[slot, nxt] = best[rows, nxt]
        # every parent of a subset gives it the same rest and counts
        new_rest = np.empty(len(masks))
        new_rest[slot] = rest[rows] - (bound.into + bound.out)[nxt]
        new_left = np.empty((len(masks), left.shape[1]), dtype=np.int64)
        new_left[slot] = left[rows] - per_tool[nxt]
        rest, left = new_rest, new_left
    if not len(masks):
        return ExactResult(known, upper, states)
    totals = values[0] + end  # one subset is left: everything
    last = int(np.argmin(totals))
    found = float(totals[last])
    if not found < upper - _REL_SLACK * max(1.0, abs(upper)):
        return ExactResult(known, upper, states)
    order, mask = [last], masks[0]
    for layer_masks, layer_values in reversed(layers):
        mask = mask ^ bits[last]
        row = int(np.searchsorted(layer_masks, mask))
        last = int(np.argmin(layer_values[row] + step_cost[:, last]))
        order.append(last)
    order.reverse()
    return ExactResult(order, found, states)
