"""Precedence-safe heuristics: nearest neighbour, or-opt and 2-opt, iterated local search.

Every move is checked against the closed precedence relation before it is taken, so a
feasible start order stays feasible. Moves are evaluated for all insertion points (or
all segment ends) of one segment at once with numpy, O(n) per segment. Random feasible
segment moves ("kicks") followed by local search escape local optima that need several
moves at once, such as merging two runs of one tool across a precedence.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .cost import Instance

__all__ = ["nearest_neighbour", "local_search", "improve"]

# A move must gain more than this (s) to be taken, so float noise cannot make it cycle.
_GAIN_S = 1e-9


def nearest_neighbour(instance: Instance, *, keep_tool: bool = False) -> list[int]:
    """Greedy order: from the start, always the cheapest next step whose predecessors are done.

    Parameters
    ----------
    instance : Instance
    keep_tool : bool
        Prefer any ready step that needs no tool change over every one that does (a
        tool-grouping start for the local search) instead of the plain cheapest.

    Returns
    -------
    list of int, length n
        Step indices. Ties go to the step earlier in the plan.
    """
    n = instance.n
    cost = instance.transition_s
    if keep_tool:  # one tool change outweighs any motion
        cost = instance.motion_s + instance.change_s * (1.0 + instance.motion_s.max())
    waiting = instance.before.sum(axis=0).astype(np.int64)  # unfinished predecessors per step
    done = np.zeros(n, dtype=bool)
    order, current = [], n
    for _ in range(n):
        ready = np.flatnonzero(~done & (waiting == 0))
        j = int(ready[np.argmin(cost[current, ready])])
        order.append(j)
        done[j] = True
        waiting -= instance.before[j]
        current = j
    return order


def _extended_before(instance: Instance) -> np.ndarray:
    """(n + 2, n + 2) bool: the precedences plus 'start before all, end after all'."""
    n = instance.n
    ext = np.zeros((n + 2, n + 2), dtype=bool)
    ext[:n, :n] = instance.before
    ext[n, :n] = True
    ext[n, n + 1] = True
    ext[:n, n + 1] = True
    return ext


def _or_opt_pass(seq: np.ndarray, cost: np.ndarray, ext: np.ndarray, lengths: Sequence[int]) -> tuple[np.ndarray, bool]:
    """One pass of segment moves (first improvement per segment start, best place for it).

    Returns the new sequence (sentinels included) and whether it improved.
    """
    improved = False
    a = 1
    while a < len(seq) - 1:
        moved = False
        for length in lengths:
            b = a + length  # segment is seq[a:b]
            if b > len(seq) - 1:
                break
            seg = seq[a:b]
            rest = np.concatenate([seq[:a], seq[b:]])
            # the segment's inner arcs stay as they are, so only its two end arcs count
            gain = cost[seq[a - 1], seg[0]] + cost[seg[-1], seq[b]] - cost[seq[a - 1], seq[b]]
            # insertion between rest[q] and rest[q + 1], for every q at once
            add = cost[rest[:-1], seg[0]] + cost[seg[-1], rest[1:]] - cost[rest[:-1], rest[1:]]
            must_precede = ext[rest[:, None], seg[None, :]].any(axis=1)  # rest that must stay before seg
            must_follow = ext[seg[:, None], rest[None, :]].any(axis=0)   # rest that must stay after seg
            lo = int(np.flatnonzero(must_precede).max())
            hi = int(np.flatnonzero(must_follow).min())
            window = add[lo:hi] - gain
            q = int(np.argmin(window))
            if window[q] < -_GAIN_S:
                q += lo
                seq = np.concatenate([rest[: q + 1], seg, rest[q + 1:]])
                improved = moved = True
                break
        if not moved:
            a += 1
    return seq, improved


def _two_opt_pass(seq: np.ndarray, cost: np.ndarray, ext: np.ndarray) -> tuple[np.ndarray, bool]:
    """One pass of segment reversals (asymmetric costs: the reversed inner arcs are re-summed)."""
    improved = False
    m = len(seq)
    i = 1
    first_after = forward = backward = None
    while i < m - 2:
        if first_after is None:  # recomputed after each reversal
            later = np.triu(ext[np.ix_(seq, seq)], k=1)
            # first later position that must stay after position t, for each t
            first_after = np.where(later.any(axis=1), later.argmax(axis=1), m)
            forward = np.concatenate([[0.0], np.cumsum(cost[seq[:-1], seq[1:]])])  # forward[t]: arcs before t
            backward = np.concatenate([[0.0], np.cumsum(cost[seq[1:], seq[:-1]])])
        limit = np.minimum.accumulate(first_after[i:]) - 1  # a reversal [i..k] needs k <= limit
        ks = np.arange(i + 1, m - 1)
        ok = ks <= limit[ks - i]
        if not ok.any():
            i += 1
            continue
        ks = ks[ok]
        delta = (cost[seq[i - 1], seq[ks]] + cost[seq[i], seq[ks + 1]]
                 - cost[seq[i - 1], seq[i]] - cost[seq[ks], seq[ks + 1]]
                 + (backward[ks] - backward[i]) - (forward[ks] - forward[i]))
        best = int(np.argmin(delta))
        if delta[best] < -_GAIN_S:
            k = int(ks[best])
            seq = np.concatenate([seq[:i], seq[i:k + 1][::-1], seq[k + 1:]])
            improved = True
            first_after = None
        else:
            i += 1
    return seq, improved


def _tool_runs(seq: np.ndarray, tools: np.ndarray) -> list[int]:
    """Lengths of maximal runs of one tool, to try moving whole runs (tool grouping)."""
    inner = tools[seq[1:-1]]
    cuts = np.flatnonzero(inner[1:] != inner[:-1]) + 1
    runs = np.diff(np.concatenate([[0], cuts, [len(inner)]]))
    return sorted({int(r) for r in runs if r > 3})


def local_search(instance: Instance, order: Sequence[int], *, max_passes: int = 100) -> list[int]:
    """Improve a feasible `order` by or-opt (segments of 1-3 steps and whole tool runs) and 2-opt.

    Parameters
    ----------
    instance : Instance
    order : sequence of int, length n
        A feasible order (step indices).
    max_passes : int
        Bound on rounds of (or-opt, 2-opt); each round improves or the search stops.

    Returns
    -------
    list of int
        A feasible order no more expensive than `order`.
    """
    n = instance.n
    if n < 2:
        return list(order)
    cost = instance.transition_s
    ext = _extended_before(instance)
    tools = np.array(list(instance.tools) + ["", ""], dtype=object)
    seq = np.concatenate([[n], np.asarray(order, dtype=np.int64), [n + 1]])
    for _ in range(max_passes):
        seq, moved = _or_opt_pass(seq, cost, ext, [1, 2, 3] + _tool_runs(seq, tools))
        seq, reversed_ = _two_opt_pass(seq, cost, ext)
        if not (moved or reversed_):
            break
    return [int(x) for x in seq[1:-1]]


def _path_cost(cost: np.ndarray, n: int, order: Sequence[int]) -> float:
    path = np.concatenate([[n], np.asarray(order, dtype=np.int64), [n + 1]])
    return float(cost[path[:-1], path[1:]].sum())


def _kick(order: list[int], ext: np.ndarray, n: int, rng: np.random.Generator, moves: int = 3) -> list[int]:
    """Move `moves` random segments of 1-3 steps to random feasible places (a perturbation)."""
    seq = np.concatenate([[n], np.asarray(order, dtype=np.int64), [n + 1]])
    for _ in range(moves):
        length = int(rng.integers(1, 4))
        a = int(rng.integers(1, max(len(seq) - length, 2)))
        seg = seq[a:a + length]
        rest = np.concatenate([seq[:a], seq[a + length:]])
        lo = int(np.flatnonzero(ext[rest[:, None], seg[None, :]].any(axis=1)).max())
        hi = int(np.flatnonzero(ext[seg[:, None], rest[None, :]].any(axis=0)).min())
        q = int(rng.integers(lo, hi))
        seq = np.concatenate([rest[: q + 1], seg, rest[q + 1:]])
    return [int(x) for x in seq[1:-1]]


def _default_kicks(n: int) -> int:
    return 40 if n <= 30 else 20 if n <= 60 else 5 if n <= 120 else 0


def improve(instance: Instance, starts: Sequence[Sequence[int]], *, kicks: int | None = None,
            seed: int = 0) -> list[int]:
    """Best local optimum from several feasible start orders, then iterated local search.

    Parameters
    ----------
    instance : Instance
    starts : sequence of orders
        Feasible start orders (step indices).
    kicks : int, optional
        Rounds of perturb-and-improve on the best order, kept when they gain (escapes local
        optima that need several moves at once, such as merging two runs of one tool).
        Default 40 up to 30 steps, falling to none above 120: a round costs O(n^2) per
        pass, and the exact methods check the small plans.
    seed : int
        Seed of the perturbations.

    Returns
    -------
    list of int
    """
    n = instance.n
    cost = instance.transition_s
    best, best_cost = None, np.inf
    for start in starts:
        order = local_search(instance, start)
        total = _path_cost(cost, n, order)
        if total < best_cost - _GAIN_S:
            best, best_cost = order, total
    if n < 4:
        return best
    ext = _extended_before(instance)
    rng = np.random.default_rng(seed)
    for _ in range(_default_kicks(n) if kicks is None else kicks):
        order = local_search(instance, _kick(best, ext, n, rng))
        total = _path_cost(cost, n, order)
        if total < best_cost - _GAIN_S:
            best, best_cost = order, total
    return best
