"""Group moves: parts that block each other leave together, as one rigid unit.

When no single part can leave, the planner looks at who blocked whom in the tries it made.
Parts that block each other (a strongly connected component of that blocking graph: the
plates and rivets of a riveted joint, the links of a chain) can only leave together; so can
a set of parts touching each other that nothing else holds. Such a group is swept as one
unit, every member against the parts outside it, along the preferred directions first
(``up``, the axes, then a sphere lattice). A group that is all that is left leaves as one
unit by definition: nothing is in its way.

Examples
--------
>>> blocking_groups({"a": {"b"}, "b": {"a"}, "c": {"a"}}, {"a", "b", "c"})
[('a', 'b')]
"""

from __future__ import annotations

import networkx as nx
import numpy as np

from ..geometry.sweep import CollisionWorld
from .space import WORLD_AXES, fibonacci_sphere

__all__ = ["blocking_groups", "group_directions", "free_group_direction"]


def blocking_groups(blocked_by: dict[str, set[str]], state: set[str]) -> list[tuple[str, ...]]:
    """Groups of parts in `state` that block each other, smallest first.

    Parameters
    ----------
    blocked_by : dict of str to set of str
        For each part, every part that blocked one of its tried directions.
    state : set of str
        The parts still in place.

    Returns
    -------
    list of tuple of str
        The strongly connected components of more than one part of the graph ``p -> q``
        (q blocked p), each sorted, ordered by size and then name.
    """
    graph = nx.DiGraph()
    graph.add_nodes_from(sorted(state))
    graph.add_edges_from((p, q) for p, blockers in blocked_by.items() if p in state for q in blockers if q in state)
    groups = [tuple(sorted(c)) for c in nx.strongly_connected_components(graph) if len(c) > 1]
    return sorted(groups, key=lambda g: (len(g), g))


def group_directions(up: np.ndarray | None, n: int = 96) -> np.ndarray:
    """(k, 3) unit directions to try for a group: `up` first, the six axes, then a lattice of
    `n`, each block ordered by closeness to `up`."""
    lift = np.zeros(3) if up is None else np.asarray(up, dtype=np.float64)
    blocks = [b[np.argsort(-(b @ lift), kind="stable")] for b in (WORLD_AXES, fibonacci_sphere(n))]
    return np.vstack(([lift] if up is not None else []) + blocks)


def free_group_direction(world: CollisionWorld, group, others, directions: np.ndarray):
    """The first of `directions` along which every part of `group` leaves `others` free.

    Returns
    -------
    (direction (3,), distance) or None
        Distance: the travel until the whole group is past every part of `others` in its
        shadow (units).
    """
    others = [n for n in others if n not in set(group)]
    for d in directions:
        if all(world.sweep(part, d, others, stop_at_first=True).free for part in group):
            return d, max(world.clear_distance(part, d, others) for part in group)
    return None
