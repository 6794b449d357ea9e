"""Exact sequencing as an integer program (HiGHS) with lazily added cuts.

Variables ``x_ab`` in {0, 1} for the arcs a -> b of a Hamiltonian path from the start node
through every step to the end node. Degree rows make every node left and entered once.
Arcs that no feasible order can use are left out: b -> a when a must precede b, a -> b
when some step must come between them, start -> b when b has predecessors, a -> end when
a has successors. Then, until the solution is a feasible order:

- a subtour C gets ``sum_{a, b in C} x_ab <= |C| - 1``;
- a path that visits b before a although a must precede b gets, for the set S of the
  start and every step before a (S holds b, not a): ``x(out of S) >= 2`` -- the path must
  leave S for a and come back to S for b, then leave again for the end.

Each cut is valid for every feasible order, so the first solution that needs none is
optimal. This complements :mod:`.exact`: the DP is fast when precedences leave few
feasible subsets, the integer program when they leave many.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import highspy
import numpy as np

from .cost import Instance

__all__ = ["solve_ilp"]


def _arcs(instance: Instance) -> tuple[np.ndarray, np.ndarray]:
    n = instance.n
    before = instance.before
    start, end = n, n + 1
    between = (before.astype(np.int64) @ before.astype(np.int64)) > 0  # [a, b]: a < k < b for some k
    allowed = np.zeros((n + 2, n + 2), dtype=bool)
    allowed[:n, :n] = ~before.T & ~between & ~np.eye(n, dtype=bool)
    allowed[start, :n] = ~before.any(axis=0)
    allowed[:n, end] = ~before.any(axis=1)
    src, dst = np.nonzero(allowed)
    return src, dst


def solve_ilp(instance: Instance, known: Sequence[int], *, max_rounds: int = 500,
              time_limit_s: float = 60.0) -> list[int] | None:
    """Optimal order of `instance`, or None if no proof came within the limits.

    Parameters
    ----------
    instance : Instance
    known : sequence of int
        A feasible order, passed to HiGHS as the first incumbent.
    max_rounds : int
        Bound on solve-and-cut rounds.
    time_limit_s : float
        Bound on wall time over all rounds, s.

    Returns
    -------
    list of int or None
    """
    n = instance.n
    start, end = n, n + 1
    src, dst = _arcs(instance)
    m = len(src)
    highs = highspy.Highs()
    highs.setOptionValue("output_flag", False)
    highs.setOptionValue("mip_rel_gap", 0.0)
    highs.setOptionValue("mip_abs_gap", 1e-9)
    cost = instance.transition_s[src, dst]
    highs.addCols(m, cost, np.zeros(m), np.ones(m), 0, np.array([], dtype=np.int32),
                  np.array([], dtype=np.int32), np.array([]))
    highs.changeColsIntegrality(m, np.arange(m, dtype=np.int32),
                                np.full(m, highspy.HighsVarType.kInteger))
    for node in range(n + 2):
        for ends in ((src,) if node == start else (dst,) if node == end else (src, dst)):
            idx = np.flatnonzero(ends == node).astype(np.int32)
            highs.addRow(1.0, 1.0, len(idx), idx, np.ones(len(idx)))

    arc_index = {(int(a), int(b)): k for k, (a, b) in enumerate(zip(src, dst))}
    incumbent = np.zeros(m)
    path = [start, *known, end]
    if all((a, b) in arc_index for a, b in zip(path[:-1], path[1:])):
        incumbent[[arc_index[(a, b)] for a, b in zip(path[:-1], path[1:])]] = 1.0
        solution = highspy.HighsSolution()
        solution.col_value = incumbent.tolist()
        solution.value_valid = True
        highs.setSolution(solution)

    deadline = time.perf_counter() + time_limit_s
    for _ in range(max_rounds):
        highs.setOptionValue("time_limit", max(deadline - time.perf_counter(), 0.01))
        highs.run()
        if highs.getModelStatus() != highspy.HighsModelStatus.kOptimal:
            return None
        chosen = np.asarray(highs.getSolution().col_value) > 0.5
        successor = dict(zip(src[chosen].tolist(), dst[chosen].tolist()))
        order, node = [], successor[start]
        while node != end:
            order.append(node)
            node = successor[node]
        cuts = _subtour_cuts(successor, set(order), n, src, dst) if len(order) < n else \
            _precedence_cuts(order, instance.before, n, src, dst)
        if not cuts:
            return order
        for idx, lower, upper in cuts:
            highs.addRow(lower, upper, len(idx), idx, np.ones(len(idx)))
    return None


def _subtour_cuts(successor: dict, on_path: set, n: int, src: np.ndarray, dst: np.ndarray) -> list:
    cuts, seen = [], set(on_path)
    for first in range(n):
        if first in seen:
            continue
        cycle, node = [], first
        while node not in seen:
            seen.add(node)
            cycle.append(node)
            node = successor[node]
        inside = np.zeros(n + 2, dtype=bool)
        inside[cycle] = True
        idx = np.flatnonzero(inside[src] & inside[dst]).astype(np.int32)
        cuts.append((idx, -highspy.kHighsInf, float(len(cycle) - 1)))
    return cuts


def _precedence_cuts(order: list[int], before: np.ndarray, n: int, src: np.ndarray, dst: np.ndarray) -> list:
    rank = np.empty(n, dtype=np.int64)
    rank[order] = np.arange(n)
    a_idx, b_idx = np.nonzero(before)
    late = rank[a_idx] > rank[b_idx]
    # every prefix that holds b but not a gives a violated cut
    prefixes = sorted({t for a, b in zip(a_idx[late], b_idx[late]) for t in range(rank[b] + 1, rank[a] + 1)})
    cuts = []
    for t in prefixes:
        inside = np.zeros(n + 2, dtype=bool)
        inside[n] = True
        inside[order[:t]] = True
        idx = np.flatnonzero(inside[src] & ~inside[dst]).astype(np.int32)
        cuts.append((idx, 2.0, highspy.kHighsInf))
    return cuts
