"""Which orders of a plan's steps stay feasible: the precedence relation.

Two sources, in this order:

1. ``Step.after`` (the planner fills it): every part the sweep along the step's chosen
   direction hits in the *full* assembly. Removing all of them first clears the path in
   any state, so an order is feasible when each step comes after those of its `after`
   parts that are steps too (parts never removed stay in place and are ignored).
2. Otherwise, the plan's own order, relaxed inside each group of steps with the same
   ``(subgraph, level)``: the planner found every part of a level removable in the state
   where the level started, and removing more parts first only frees space (translation
   only, no stability), so those steps may be permuted; everything else keeps its order.

Both rules add gravity stability (:mod:`glare.planning.stability`): a step's parts leave
before the parts that held them up in the assembly (``Step.held_by``), so every order kept
places what holds a part before the part; and a step nothing holds (``support`` is
``unheld``) leaves before every step after it, so in the assembly it is placed no earlier
and held by hand no longer. Each state stays as stable as in the checked order.

The `after` records are used only if the plan's own order satisfies them. A plan whose
order breaks one of its own `after` records is inconsistent, and then the conservative
level rule (2) applies, with a logged warning. Under rule 2 a plan whose steps all share
one level and subgraph may be reordered freely: the level says each part was removable
from the full assembly. (A plan file without levels reads as all level 0, so it gets the
same freedom; give such files levels or `after` records.)
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

import numpy as np

from ..model.plan import Step

__all__ = ["precedence_matrix", "transitive_closure", "respects", "AFTER", "LEVELS"]

log = logging.getLogger(__name__)

AFTER = "after"
LEVELS = "levels"


def transitive_closure(before: np.ndarray) -> np.ndarray:
    """Transitive closure of a boolean relation (Warshall, one vectorised pass per node).

    Parameters
    ----------
    before : (n, n) bool
        ``before[a, b]``: a must come before b.

    Returns
    -------
    (n, n) bool
    """
    closed = np.array(before, dtype=bool, copy=True)
    for k in range(len(closed)):
        closed |= np.outer(closed[:, k], closed[k, :])
    return closed


def precedence_matrix(steps: Sequence[Step], interfering: Sequence[tuple[str, str]] = ()) -> tuple[np.ndarray, str]:
    """The precedence relation over `steps` (in the plan's order) and which rule gave it.

    Parameters
    ----------
    steps : sequence of Step, length n
    interfering : sequence of (str, str)
        Pairs that already overlap at rest (``Plan.interfering``). Their plan order is kept
        under the `after` rule: a sweep judges such a pair by new penetration only, a
        judgement another collision method may draw differently, so the order the planner
        checked is the only one known to be safe.

    Returns
    -------
    before : (n, n) bool
        Transitively closed; ``before[a, b]`` means step a must come before step b. The
        plan's own order always satisfies it.
    rule : str
        :data:`AFTER` or :data:`LEVELS` (see the module docstring).

    Examples
    --------
    >>> from glare.model import Step
    >>> steps = [Step(0, "cap", 0, "free", (0, 0, 1), 5.0),
    ...          Step(1, "body", 1, "free", (0, 0, 1), 5.0, after=("cap",))]
    >>> before, rule = precedence_matrix(steps)
    >>> before.astype(int).tolist(), rule
    ([[0, 1], [0, 0]], 'after')
    """
    n = len(steps)
    index = {name: i for i, s in enumerate(steps) for name in s.parts}
    held = np.zeros((n, n), dtype=bool)
    for a, step in enumerate(steps):
        for name in step.held_by:
            b = index.get(name)
            if b is not None and b != a:
                held[a, b] = True
        if step.support == "unheld":
            held[a, a + 1:] = True
    if np.tril(held).any():
        log.warning("the plan's order places parts before what holds them up (held_by); those records are ignored")
        held[:] = False
    before = held.copy()
    if any(s.after for s in steps):
        for b, step in enumerate(steps):
            for name in step.after:
                a = index.get(name)
                if a is not None and a != b:
                    before[a, b] = True
        for pair in interfering:
            i, j = sorted(index.get(p, -1) for p in pair)
            if 0 <= i < j:  # a pair inside one group step leaves together: no order to keep
                before[i, j] = True
        broken = np.argwhere(np.tril(before))
        if not len(broken):
            return transitive_closure(before), AFTER
        a, b = broken[0]
        log.warning(
            "plan order removes %r before %r although %r lists %r in 'after'; the after records are "
            "inconsistent, so only steps of one (subgraph, level) are reordered",
            steps[b].part, steps[a].part, steps[b].part, steps[a].part,
        )
    group = np.array([(s.subgraph, s.level) for s in steps], dtype=np.int64).reshape(n, 2)
    same = (group[:, None, :] == group[None, :, :]).all(axis=2)
    before = np.triu(~same, k=1) | held
    return transitive_closure(before), LEVELS


def respects(order: Sequence[int], before: np.ndarray) -> bool:
    """True when the permutation `order` (step indices) puts every a before each b with ``before[a, b]``."""
    rank = np.empty(len(order), dtype=np.int64)
    rank[np.asarray(order, dtype=np.int64)] = np.arange(len(order))
    a, b = np.nonzero(before)
    return bool(np.all(rank[a] < rank[b]))
