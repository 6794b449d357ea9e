"""How far a removal carries a part (until it is clear), the fixture in its way, and the
last-resort hands kept last where the task chooses grasps."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import trimesh

pytest.importorskip("pinocchio")
pytest.importorskip("toppra")

from glare.cell.arm import Arm, flange_pose  # noqa: E402
from glare.cell.task import TaskOptions, build_task  # noqa: E402
from glare.model.assembly import Assembly, Part  # noqa: E402
from glare.model.hand import ParallelGripper  # noqa: E402
from glare.model.plan import Plan, Step  # noqa: E402
from glare.optimization import default_robot  # noqa: E402

from .conftest import TOP, box, grasp, layout, wall_scene  # noqa: E402

#: A 30 mm deep slot in a block (its floor and its cap, one part) and a peg in it that
#: sticks 50 mm out along +x, grasped from above there.
_PEG_GRASP = grasp([60.0, 0.0, 60.0], [0, 0, -1], [0, 1, 0])


def _slot_scene(distance: float) -> tuple[Assembly, Plan]:
    floor = trimesh.creation.box(bounds=[[-30, -30, 0], [30, 30, 40]])
    cap = trimesh.creation.box(bounds=[[-30, -30, 60], [30, 30, 80]])
    block = trimesh.util.concatenate([floor, cap])
    assembly = Assembly("slot", (box("peg", [0, -10, 40], [80, 10, 60]), Part("block", block.vertices, block.faces)))
    plan = Plan("slot", "", ("peg", "block"), True, steps=(
        Step(0, "peg", 0, "free", (1, 0, 0), distance, tool="gripper", grasp=_PEG_GRASP),
        Step(1, "block", 0, "free", (0, 0, 1), 80.0, tool="gripper")),
        fixture="block", hands=(ParallelGripper(),), executable=True)
    return assembly, plan


def test_a_removal_ends_where_the_part_is_clear_not_at_the_planned_distance():
    # Planned 600 mm out along +x (as if clearing a long assembly's extent): with the 30 mm
    # standoff the Panda, 450 mm behind, cannot follow it there; the peg and the hand are a
    # standoff clear of the slot once its back end is 30 mm past the block's face, 60 mm
    # out, which it reaches.
    assembly, plan = _slot_scene(600.0)
    arm = Arm(layout().arm, "mm")
    hand = ParallelGripper()
    far = flange_pose(_PEG_GRASP.pose, hand)
    far[:3, 3] += [630.0, 0.0, 0.0]
    assert not arm.ik(far).ok  # the planned distance is out of reach
    task, planned = build_task(plan, assembly, layout(), default_robot(), order="disassembly")
    assert task.executable and planned.executable
    segments = {g.kind.value: g for g in task.steps[0].segments}
    tcp = arm.fk(segments["remove"].q[-1])
    tcp[:3, 3] += tcp[:3, 2] * hand.flange_offset
    offset = tcp[:3, 3] - _PEG_GRASP.pose[:3, 3]
    assert offset[1:] == pytest.approx([0.0, 0.0], abs=0.1)
    clear, tol = default_robot().approach_distance, TaskOptions().clear_tol_mm
    assert clear - 0.1 <= offset[0] - 30.0 <= clear + tol + 0.1
    # There the peg really is that clear of the block: exact mesh distance, another library.
    moved = trimesh.Trimesh(assembly.part("peg").vertices + offset, assembly.part("peg").triangles)
    _, gaps, _ = trimesh.proximity.closest_point(assembly.part("block").mesh, moved.vertices)
    assert gaps.min() >= clear - 0.1
    # The same program for an assembly task: the insertion starts where the removal ended.
    task, _ = build_task(plan, assembly, layout(), default_robot())
    insert = next(g for g in task.steps[-1].segments if g.kind.value == "insert")
    assert np.abs(insert.q[0] - segments["remove"].q[-1]).max() < 1e-6
    assert task.executable


def test_a_removal_into_the_fixture_is_refused_as_such():
    # The post stands on the fixture and leaves downward: it goes into the fixture at once,
    # whatever grasp or order; the reason says so (the planner chose it without the cell).
    assembly, plan = wall_scene(TOP)
    plan = replace(plan, steps=(replace(plan.steps[0], direction=(0, 0, -1)), plan.steps[1]))
    task, planned = build_task(plan, assembly, layout(), default_robot())
    step = next(s for s in task.steps if s.part == "target")
    assert not step.reachable
    # (The fixture shrinks by the 0.5 mm allowance, as for the hand: a part may rest on it.)
    # Nor does turning the parts over help: the post only stands on the fixture, nothing in
    # place holds it upside down.
    assert step.reason == ("removal: target goes into the fixture after 0.5 mm along (0, 0, -1); no refixture "
                           "helps (no turn keeps the parts in place together: target would fall out (nothing "
                           "holds it turned with its (0, 0, -1) up))")
    assert not task.refixtures
    assert planned.executable is False
    # Lifted off it instead, the same post is fine.
    assert build_task(wall_scene(TOP)[1], assembly, layout(), default_robot())[0].executable


def test_a_regular_hand_the_table_is_laid_out_for_beats_the_last_resort():
    """The post's own grasp is a last-resort cup from above; the gripper from the side holds
    it too, but turned for that grasp the post lies along the table and does not fit the
    slot laid out for the cup. The task lays the table out again for the gripper and keeps
    it: no last-resort hand, no tool change."""
    from glare.cell.grasps import Holder
    from glare.geometry.sweep import CollisionWorld
    from glare.model.hand import Grasp, SuctionCup

    assembly, plan = wall_scene(TOP)
    robot = default_robot()
    holder = Holder(assembly, robot.cell, CollisionWorld(assembly))
    cup = holder.hands["microcup"]
    assert isinstance(cup, SuctionCup) and cup.last_resort
    top = np.eye(4)
    top[:3, :3] = np.diag([1.0, -1.0, -1.0])
    top[:3, 3] = [0.0, 0.0, 60.0]
    on_top = Grasp("microcup", "suction", [[0.0, 0.0, 60.0]], [0, 0, -1], 0.0, top, 1.0)
    side = grasp([0.0, 0.0, 40.0], [0, 1, 0], [1, 0, 0])  # from -y, across the arm's view
    target, wall = plan.steps
    plan = replace(plan, steps=(replace(target, grasp=on_top), wall), hands=tuple(holder.hands.values()))

    def source(step, in_place):
        return [side, on_top] if step.part == "target" else []

    source.in_turn = holder._in_turn
    task, planned = build_task(plan, assembly, layout(), robot, grasps=source)
    assert task.executable
    assert planned.step("target").grasp == side
    assert task.tool_change_s == 0.0
    # Without the split the task keeps the cup it reached first (the check that can fail).
    del source.in_turn
    task, planned = build_task(plan, assembly, layout(), robot, grasps=source)
    assert planned.step("target").grasp.tool == "microcup"


def test_with_a_cell_the_planner_takes_no_part_down_into_the_fixture():
    """The beam's base plate (part 6) lies on the floor plane, threaded on two posts under two
    caps. Planned without a cell it leaves first, downward, through where the cell's fixture
    stands; with the cell it waits until the caps are off and leaves upward along the posts,
    and the whole task is executable."""
    import glare
    from glare.cell.layout import default_layout

    bare = glare.run("example:beam", glare.RunOptions(validate=False))
    assert bare.final.step("6").direction[2] < -0.9
    result = glare.run("example:beam", glare.RunOptions(cell=default_layout(), validate=False))
    plate = result.final.step("6")
    assert plate.direction[2] > 0.9
    order = [s.part for s in result.final.steps]
    assert order.index("6") > max(order.index("0"), order.index("1"))  # after the caps
    assert result.task.executable and result.final.executable
    assert not [s for s in result.final.steps if s.direction[2] < -0.5 and s.part != result.final.fixture]
