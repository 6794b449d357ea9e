"""Module moves: a subassembly leaves in one move where that costs the robot less time.

A module is a set of parts fastened to each other (:func:`.groups.fastened_modules`: screwed,
a fit drawn without clearance, or overlapping at rest): a bearing cartridge with its bearing
and shaft, a bolted bracket. The planner takes it apart one part at a time wherever single
parts can leave. :func:`module_moves` asks, for each module, whether it could instead leave
in one piece at the round its first part leaves, and keeps that plan when it is cheaper for
the cell: the module's own subplan (how it comes apart once out) runs off the line, at the
put-down place, so the cell's time is the plan's top-level sequence.

Moving a module earlier only takes obstacles away from the steps after it, so every later
step stays free; the module itself is swept against every part in place at the start of its
round, so the round's other parts may still leave in any order.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Callable

import numpy as np

from ..geometry.sweep import CollisionWorld
from ..model.assembly import Assembly
from ..model.plan import Plan, PrimitiveType, Step
from ..model.relation import RelationalModel
from ..tolerances import TOLERANCES, Tolerances
from .groups import fastened_modules, free_group_direction, group_step
from .planner import plan_apart
from .space import WORLD_AXES

__all__ = ["module_moves"]


def _moved_later(step: Step, world: CollisionWorld, state: set[str], gone: list[str], holder=None) -> Step | None:
    """`step` re-checked in a fuller `state` (the module's parts still in place): None when
    it collides there, or when its hand (held again by `holder`, a
    :class:`glare.cell.grasps.Holder`) finds no grasp there, else with its travel, grasp and
    precedences for that state."""
    d = np.asarray(step.direction, dtype=np.float64)
    grasp, after_hand = step.grasp, ()
    if holder is not None and step.grasp is not None:
        # The grasp was found without the module's parts in place: a socket that slid past the
        # shaft then may meet it now.
        twist = any(q.type is PrimitiveType.TWIST for q in step.primitives)
        grasp = holder.hold(step.parts, d, state, twist=twist).grasp
        if grasp is None:
            return None
        after_hand = holder.blocking(grasp, step.parts, d, gone)
    others = state - set(step.parts)
    distance = 0.0
    for part in step.parts:
        sweep = world.sweep(part, d, others, stop_at_first=True)
        if not sweep.free:
            return None
        distance = max(distance, world.clear_distance(part, d, others))
    after = sorted({b for part in step.parts for b in world.sweep(part, d, gone).blockers} | set(after_hand))
    primitives = list(step.primitives)
    moves = [k for k, q in enumerate(primitives) if q.type in (PrimitiveType.PULL, PrimitiveType.MOVE)]
    if moves and distance > step.distance:
        primitives[moves[-1]] = replace(primitives[moves[-1]], distance=distance)
    return replace(step, distance=max(step.distance, distance), primitives=tuple(primitives), after=tuple(after),
                   grasp=grasp)


def _with_module(plan: Plan, assembly: Assembly, relations: RelationalModel, world: CollisionWorld, module,
                 *, up, tolerances: Tolerances, options: dict, holder=None) -> Plan | None:
    """`plan` with `module` moved as one unit at the first round where it can leave in one
    piece, its parts kept in place until then; None where no round between its first and
    its last part's lets it, or where it does not come apart on its own."""
    inside = set(module)
    steps = list(plan.steps)
    if any(inside & set(s.parts) and not set(s.parts) <= inside for s in steps):
        return None  # a group step mixes the module with other parts: it already moves them together
    own = [s for s in steps if inside & set(s.parts)]
    if len(own) < 2:
        return None  # one step moves the whole module already
    rest = [s for s in steps if not inside & set(s.parts)]
    # A module leaves the way one of its parts did, or up, or along an axis: the sphere
    # lattice of a stuck round is not needed where every part could leave on its own.
    lift = [] if up is None else [np.asarray(up, dtype=np.float64)]
    directions = np.unique(np.round(np.vstack(lift + [WORLD_AXES] + [s.vector for s in own]), 12), axis=0)
    directions = directions[np.argsort(-(directions @ (lift[0] if lift else np.zeros(3))), kind="stable")]
    rechecked: dict[int, Step | None] = {}  # a step's state does not depend on the round tried
    for level in sorted({s.level for s in steps if own[0].level <= s.level <= own[-1].level}):
        gone = [p for t in rest if t.level < level for p in t.parts]
        state = set(plan.parts) - set(gone)
        leaves = free_group_direction(world, tuple(module), state, directions)
        if leaves is None:
            continue
        # The rounds from the module's first to this one: each of their steps must also
        # pass the module, now still in place.
        for i, s in enumerate(rest):
            if own[0].level <= s.level <= level and i not in rechecked:
                before = [p for t in rest if t.level < s.level for p in t.parts]
                rechecked[i] = _moved_later(s, world, set(plan.parts) - set(before), before, holder)
        if any(rechecked[i] is None for i, s in enumerate(rest) if own[0].level <= s.level <= level):
            continue
        subplan = plan_apart(assembly, relations, module, tolerances=tolerances, up=up, **options)
        if subplan is None:
            return None
        direction, distance = leaves
        in_place = [r for r in relations if set(r.parts) <= state]
        unit = group_step(assembly, world, module, direction, distance, index=0, level=level, relations=in_place,
                          gone=gone, tolerances=tolerances, subplan=subplan)
        kept = [rechecked[i] if own[0].level <= s.level <= level else s for i, s in enumerate(rest)]
        at = next((i for i, s in enumerate(kept) if s.level >= level), len(kept))
        ordered = kept[:at] + [unit] + kept[at:]
        return replace(plan, steps=tuple(replace(s, index=i) for i, s in enumerate(ordered)))
    return None


def module_moves(plan: Plan, assembly: Assembly, relations: RelationalModel, world: CollisionWorld,
                 cost: Callable[[Plan], float], *, up=(0.0, 0.0, 1.0), tolerances: Tolerances = TOLERANCES,
                 admissible: Callable[[Plan, Plan], bool] | None = None, holder=None, **options) -> Plan:
    """`plan` with each module that can leave in one piece moved so, where `cost` says it pays.

    Parameters
    ----------
    plan : Plan
        A disassembly plan of `assembly` (any steps; group steps are kept as they are).
    assembly : Assembly
    relations : RelationalModel
        The relations planned with: they name the modules.
    world : CollisionWorld
        The planner's collision world of `assembly`.
    cost : callable
        ``cost(plan) -> seconds``: the cell's robot time of a plan's top-level sequence
        (:func:`glare.optimization.sequence_cost`'s ``total_s`` in :func:`glare.run`).
    up : (3,) float or None
        Preferred lifting direction, as :func:`glare.plan`'s.
    tolerances : Tolerances
    admissible : callable or None
        ``admissible(candidate, current) -> bool``: a further test a plan with one more
        module move must pass against the plan it would replace (:func:`glare.run`: no
        more states of the assembly order needing a hand).
    holder : glare.cell.grasps.Holder or None
        With grasps: each step that now runs with the module still in place is held again
        there, and a round where its hand finds no grasp does not take the module.
    **options
        :func:`glare.plan` options for the modules' subplans (``interference``,
        ``n_directions``, ``max_candidates``, ``fallback``).

    Returns
    -------
    Plan
        Each module moved keeps its parts together in one step with its ``subplan``, and
        the plan's warnings say what it saved: "module A, B leaves as one unit: 12.3 s of
        robot time instead of 15.9 s". A module whose one move costs more stays in parts.
    """
    modules = fastened_modules(relations, plan.interfering, plan.parts, tolerances)
    notes = []
    best, best_s = plan, None
    for module in modules:
        if not set(module) <= {p for s in best.steps for p in s.parts}:
            continue  # the plan never removes all of it
        candidate = _with_module(best, assembly, relations, world, module, up=up, tolerances=tolerances,
                                 options=options, holder=holder)
        if candidate is None:
            continue
        best_s = cost(best) if best_s is None else best_s
        candidate_s = cost(candidate)
        if candidate_s < best_s and (admissible is None or admissible(candidate, best)):
            notes.append(f"module {', '.join(module)} leaves as one unit: {candidate_s:.1f} s of robot time "
                         f"instead of {best_s:.1f} s")
            best, best_s = candidate, candidate_s
    return replace(best, warnings=tuple(best.warnings) + tuple(notes)) if notes else best
