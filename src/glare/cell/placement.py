"""Which side of the assembly the arm stands on: the one from which it does the most steps.

A cell written in the ``bounds`` frame (:mod:`glare.cell.layout`) stands the arm beside one
side of the assembly's bounds, the long one by default. An assembly whose fasteners leave
towards all four sides (a pump housing screwed shut from every face) has steps only the far
side reaches: a key that must come in towards the arm from the far face, a hand pointing away
from the arm on the near face so close that the wrist would fold into the base. With the cell
file's ``[cell] choose_side = true``, :func:`build_task_on_best_side` rates each of the four
sides (:meth:`~glare.cell.layout.CellLayout.sides`, the whole cell turned about the vertical
through the bounds' bottom centre), each with the arm at the file's standoff and nearer and
farther (:func:`placements`: a plug low on the far face wants the arm near, one on the near
face wants room in front of the base), by a quick reach check (:func:`reach_score`) where the
task built as the file writes it is not executable; where another placement rates higher, it
builds the task there too and keeps it only where the full check
(:func:`glare.cell.task.build_task`) finds strictly more steps reachable than as written. On
a tie the written placement stays, an executable task is never rebuilt, and a placement that
is kept says so in the plan's warnings.

The quick check is inverse kinematics alone (no link collision, no path): a step counts when
one of its grasps (its own, then the grasp planner's first few others) has joint solutions at
its pre-grasp and at the grasp. Reaching those two poses is necessary for the full check
(where a removal ends, a standoff clear of what is in place, needs the exact distances of the
full check), so a side the full check prefers is rarely rated lower; the
full check decides.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from ..model.assembly import Assembly
from ..model.plan import Plan
from ..model.task import Task, TaskOrder
from ..optimization.robot import Robot
from ..tolerances import mm_per_unit
from .arm import Arm, flange_pose
from .layout import CellLayout
from .task import GraspSource, TaskOptions, build_task

__all__ = ["reach_score", "placements", "build_task_on_best_side"]

#: The grasp planner's other grasps a step tries in the quick check when its own fails (the
#: full check tries more; a few tell a side that reaches the part from one that does not).
_QUICK_ALTERNATIVES = 4
#: Random IK restarts per pose in the quick check (the full check's first solve takes 16).
_QUICK_RESTARTS = 8
#: The arm's standoffs rated on each side, as shares of the cell file's (``[arm] standoff``),
#: the file's first: nearer, a hand pointing back at the arm reaches a low drive on the far
#: face; farther, a hand pointing away from it on the near face leaves the wrist room in front
#: of the base (the diaphragm pump's plugs, one on each face).
_STANDOFF_SHARES = (1.0, 2.0 / 3.0, 4.0 / 3.0)


def reach_score(layout: CellLayout, plan: Plan, assembly: Assembly, robot: Robot,
                grasps: GraspSource | None = None, *, seed: int = 0) -> int:
    """How many of `plan`'s steps the arm of `layout` reaches by IK alone (see the module).

    Parameters
    ----------
    layout : CellLayout
        As read from the cell file; placed here against the assembly's bounds.
    plan : Plan
        Steps with grasps, in disassembly order; the fixture's step does not count.
    assembly : Assembly
    robot : Robot
        For the approach standoff (``approach_distance``).
    grasps : GraspSource or None
        The other grasps of a step whose own the arm does not reach; None: its own only.
    seed : int
        Seeds IK's random restarts.

    Returns
    -------
    int
        Steps with a grasp whose pre-grasp and grasp have joint solutions.
    """
    placed = layout.placed(assembly.bounds, assembly.units)
    arm = Arm(placed.arm, assembly.units)
    standoff = robot.approach_distance * mm_per_unit(robot.units) / mm_per_unit(assembly.units)
    removed: set[str] = set()
    count = 0
    for step in plan.steps:
        if step.part == plan.fixture:
            continue
        in_place = [p for p in assembly.names if p not in removed]
        removed.update(step.parts)
        tried = [step.grasp] if step.grasp is not None else []
        reached = any(_reaches(arm, plan, g, standoff, seed) for g in tried)
        if not reached and grasps is not None:
            others = [g for g in grasps(step, in_place)
                      if not any(g is t or g == t for t in tried)][:_QUICK_ALTERNATIVES]
            reached = any(_reaches(arm, plan, g, standoff, seed) for g in others)
        count += reached
    return count


def _reaches(arm: Arm, plan: Plan, grasp, standoff: float, seed: int) -> bool:
    """Whether `arm` has joint solutions at `grasp`'s pre-grasp and grasp."""
    try:
        hand = plan.hand(grasp.tool)
    except KeyError:
        return False
    pose = np.asarray(grasp.pose, dtype=np.float64)
    pre = pose.copy()
    pre[:3, 3] -= np.asarray(grasp.approach) * standoff
    q = None
    for tcp in (pre, pose):
        result = arm.ik(flange_pose(tcp, hand), [] if q is None else [q], n_random=_QUICK_RESTARTS, seed=seed,
                        measure=False)
        if not result.ok:
            return False
        q = result.q
    return True


def _side_name(layout: CellLayout, assembly: Assembly, of: str = "") -> str:
    """Where the arm of `layout` stands: "the -x side" and so on, in the assembly's frame, then
    `of`, then its standoff where the layout has one ("the -x side, 300 mm from it")."""
    placed = layout.placed(assembly.bounds, assembly.units)
    centre = (np.asarray(assembly.bounds[0]) + np.asarray(assembly.bounds[1])) / 2
    offset = np.asarray(placed.arm.base)[:2] - centre[:2]
    axis = int(np.argmax(np.abs(offset)))
    name = f"the {'+' if offset[axis] > 0 else '-'}{'xy'[axis]} side{of}"
    if layout.arm_standoff is not None:
        name += f", {layout.arm_standoff:.0f} {layout.units} from it"
    return name


def placements(layout: CellLayout) -> tuple[CellLayout, ...]:
    """Where the arm may stand: `layout` itself first, then turned to the assembly's other
    sides (:meth:`~glare.cell.layout.CellLayout.sides`), and with a standoff, each side again
    nearer and farther (``_STANDOFF_SHARES``)."""
    sides = layout.sides()
    if layout.arm_standoff is None:
        return sides
    return tuple(side if k == 1.0 else replace(side, arm_standoff=layout.arm_standoff * k)
                 for k in _STANDOFF_SHARES for side in sides)


def build_task_on_best_side(plan: Plan, assembly: Assembly, layout: CellLayout, robot: Robot, *,
                            order: TaskOrder | str = TaskOrder.ASSEMBLY, grasps: GraspSource | None = None,
                            options: TaskOptions = TaskOptions(),
                            timings: dict | None = None, stability=None) -> tuple[Task, Plan]:
    """:func:`glare.cell.task.build_task` on the side of the assembly from which the arm does
    the most steps, where `layout` asks for it (``choose_side``; see the module).

    Parameters and return value are :func:`~glare.cell.task.build_task`'s. `timings` gains
    ``side_s`` (the quick checks); ``reach_s``, ``transfer_s`` and ``timing_s`` add up over
    every side built.
    """
    timings = {} if timings is None else timings
    written = replace(layout, choose_side=False)
    task, programmed = build_task(plan, assembly, written, robot, order=order, grasps=grasps, options=options,
                                  timings=timings, stability=stability)
    if not layout.choose_side or layout.frame != "bounds" or task.executable:
        return task, programmed  # every step done where the file stands the arm: no side does more
    t0 = time.perf_counter()
    sides = placements(written)
    scores = [reach_score(side, plan, assembly, robot, grasps, seed=options.seed) for side in sides]
    timings["side_s"] = time.perf_counter() - t0
    best = int(np.argmax(scores))  # the first of the highest: where the file stands it on a tie
    if best == 0:
        return task, programmed
    stages: dict[str, float] = {}
    other, other_plan = build_task(plan, assembly, sides[best], robot, order=order, grasps=grasps,
                                   options=options, timings=stages, stability=stability)
    for key, seconds in stages.items():
        timings[key] = timings.get(key, 0.0) + seconds
    reachable = sum(s.reachable for s in task.moves)
    reachable_there = sum(s.reachable for s in other.moves)
    if reachable_there <= reachable:
        return task, programmed
    note = (f"cell: the arm stands on {_side_name(sides[best], assembly, ' of the assembly')}, where it does "
            f"{reachable_there} of {len(other.moves)} steps; on {_side_name(written, assembly)}, as the cell file "
            f"writes it, {reachable}")
    return other, replace(other_plan, warnings=tuple(other_plan.warnings) + (note,))
