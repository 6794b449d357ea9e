"""Group moves: parts that block each other leave together, as one rigid unit.

When no single part can leave, the planner looks at who blocked whom in the tries it made.
Parts that block each other (a strongly connected component of that blocking graph: the
plates and rivets of a riveted joint, the links of a chain) can only leave together; so can
a set of parts touching each other that nothing else holds. Modules are the other kind of
candidate: parts fastened to each other (:func:`fastened_modules`: screwed, a fit with no
clearance, or overlapping at rest), a subassembly a cell handles as one unit
(:mod:`.modules` also moves them where that saves robot time). Such a group is swept as one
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
from ..model.assembly import Assembly
from ..model.plan import Primitive, PrimitiveType, Step
from ..model.relation import Relation, RelationType
from ..tolerances import TOLERANCES, Tolerances
from .space import WORLD_AXES, fibonacci_sphere, relative_space

__all__ = ["blocking_groups", "fastened_modules", "group_directions", "free_group_direction", "group_step"]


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


def _fastens(relation: Relation, tolerances: Tolerances) -> bool:
    """Whether `relation` holds its two parts together: a thread, or a fit whose gap is
    within the ISO 2768 deviation of its diameter (drawn at nominal size: a press or
    transition fit, not a clearance hole).

    Wider than the stability rule's fastening (:class:`.stability.StabilityChecker`: threads
    and overlaps at rest only): a fit drawn without clearance says the parts belong
    together, but nothing in the geometry says it would grip a part against gravity."""
    if relation.type is RelationType.SCREWED:
        return True
    if relation.type is not RelationType.CONCENTRIC:
        return False
    radius = relation.region.radius if relation.region is not None else float("nan")
    if not np.isfinite(radius):  # a fit of unknown size (a user's relation): only an overlap grips
        return relation.clearance < 0.0
    return relation.clearance <= tolerances.linear(2.0 * radius)


def fastened_modules(relations, interfering, parts, tolerances: Tolerances = TOLERANCES) -> list[tuple[str, ...]]:
    """Modules among `parts`: connected sets of parts fastened to each other.

    Parameters
    ----------
    relations : iterable of Relation
        Screwed relations and concentric fits without clearance fasten (:func:`_fastens`).
    interfering : iterable of (str, str)
        Pairs that overlap at rest (press fits, modelled threads): they fasten too.
    parts : iterable of str
        The parts in place; a module is a connected component of more than one of them and
        fewer than all.
    tolerances : Tolerances
        ``iso_class``: how much gap a fit at nominal size may show.

    Returns
    -------
    list of tuple of str
        Each module sorted, largest first, then by name.

    Examples
    --------
    >>> fastened_modules([], [("pin", "hub"), ("hub", "disc")], ["pin", "hub", "disc", "base"])
    [('disc', 'hub', 'pin')]
    """
    names = set(parts)
    graph = nx.Graph()
    graph.add_nodes_from(sorted(names))
    graph.add_edges_from(r.parts for r in relations if set(r.parts) <= names and _fastens(r, tolerances))
    graph.add_edges_from(tuple(p) for p in interfering if set(p) <= names)
    modules = [tuple(sorted(c)) for c in nx.connected_components(graph) if 1 < len(c) < len(names)]
    return sorted(modules, key=lambda m: (-len(m), m))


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
    # The member that blocked the last direction is tried first: neighbouring directions are
    # mostly blocked by the same member, and a big group has many that are never in the way.
    members = list(group)
    for d in directions:
        for k, part in enumerate(members):
            if not world.sweep(part, d, others, stop_at_first=True).free:
                members.insert(0, members.pop(k))
                break
        else:
            return d, max(world.clear_distance(part, d, others) for part in group)
    return None


def group_step(assembly: Assembly, world: CollisionWorld, group, direction, distance: float, *, index: int,
               level: int, relations, gone, tolerances: Tolerances = TOLERANCES, subplan=None) -> Step:
    """The step that moves `group` as one rigid unit along `direction` by `distance`.

    The robot grasps the group's biggest part (by bounding box), which leads ``parts``; its
    sdof is the one its relations to parts outside the group leave it. ``after`` lists the
    parts of `gone` (removed before) that the sweep of any member would hit.
    """
    group = tuple(group)
    inside = set(group)
    lead = max(group, key=lambda p: (float(np.prod(np.ptp(assembly.part(p).bounds, axis=0))), p))
    outside = [r for r in relations if lead in r.parts and r.other(lead) not in inside]
    d = np.asarray(direction, dtype=np.float64)
    gone = [n for n in gone if n not in inside]
    after = sorted({b for part in group for b in world.sweep(part, d, gone).blockers})
    return Step(
        index=index, part=lead, level=level,
        sdof=relative_space(lead, outside, n_directions=6, tolerances=tolerances).sdof,
        direction=d, distance=float(distance),
        primitives=(Primitive(PrimitiveType.MOVE, direction=d, distance=float(distance)), Primitive(PrimitiveType.PUT)),
        after=tuple(after), position=assembly.part(lead).mesh.centroid,
        parts=(lead,) + tuple(p for p in group if p != lead), subplan=subplan,
    )
