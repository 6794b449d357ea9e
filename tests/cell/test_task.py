"""From a plan to a task: reachability, another grasp when links collide, honest refusals."""

from __future__ import annotations

import re
from dataclasses import replace

import numpy as np
import pytest

pytest.importorskip("pinocchio")
pytest.importorskip("toppra")

from glare.cell.arm import Arm, flange_pose  # noqa: E402
from glare.cell.putdown import feeder_poses, put_down_layout  # noqa: E402
from glare.cell.task import TaskOptions, build_task  # noqa: E402
from glare.errors import ConfigError, InputError  # noqa: E402
from glare.io.task_json import read_task, write_task  # noqa: E402
from glare.model.assembly import Assembly  # noqa: E402
from glare.model.hand import ParallelGripper  # noqa: E402
from glare.model.plan import Step  # noqa: E402
from glare.optimization import default_robot  # noqa: E402

from .conftest import SIDE, TOP, box, grasp, layout, wall_scene  # noqa: E402


def test_every_step_reachable_and_within_the_limits(top_task, tmp_path):
    assembly, plan, task, planned = top_task
    assert planned.executable and task.executable
    assert [s.part for s in task.steps] == ["wall", "target"]  # assembly order
    arm = Arm(layout().arm, "mm")
    segments = [g for s in task.steps for g in s.segments]
    assert [g.kind.value for g in segments] == ["transfer", "approach", "grasp", "remove", "transfer", "insert",
                                                "release", "return", "transfer"]
    for before, after in zip(segments[:-1], segments[1:], strict=True):
        assert np.abs(before.q[-1] - after.q[0]).max() < 1e-6  # one continuous motion
    for g in segments:
        if len(g.t) > 1 and g.t[-1] > 0:
            speed = np.abs(np.diff(g.q, axis=0)) / np.diff(g.t)[:, None]
            assert np.all(speed <= arm.max_velocity * (1 + 1e-3))
    # The insertion ends with the hand at the grasp, the part at its assembled pose.
    insert = next(g for g in segments if g.kind.value == "insert")
    reached = arm.fk(insert.q[-1])
    assert np.linalg.norm(reached[:3, 3] - flange_pose(TOP.pose, ParallelGripper())[:3, 3]) < 0.1
    assert insert.gripper.value == "closed"
    assert task.robot_time_s == pytest.approx(sum(g.duration for g in segments))
    # glare.task/1 round trip.
    back = read_task(write_task(task, tmp_path / "t.json"))
    assert back.order == task.order and back.joint_names == task.joint_names
    assert np.allclose(back.steps[1].segments[3].q, task.steps[1].segments[3].q, atol=1e-6)


def test_disassembly_order_removes_and_puts_down(top_task):
    assembly, plan, _, _ = top_task
    task, _ = build_task(plan, assembly, layout(), default_robot(), order="disassembly")
    assert task.order.value == "disassembly"
    target = task.steps[0]
    assert target.part == "target"
    assert [g.kind.value for g in target.segments][:5] == ["transfer", "approach", "grasp", "remove", "transfer"]
    arm = Arm(layout().arm, "mm")
    release = next(g for g in target.segments if g.kind.value == "release")
    on_table = target.feeder @ TOP.pose
    assert on_table[2, 2] == pytest.approx(-1.0)  # picked from above on the table
    assert np.linalg.norm(arm.fk(release.q[0])[:3, 3] - flange_pose(on_table, ParallelGripper())[:3, 3]) < 0.1


def test_a_link_collision_forces_another_grasp():
    assembly, plan = wall_scene(SIDE)
    task, planned = build_task(plan, assembly, layout(), default_robot())
    step = next(s for s in task.steps if s.part == "target")
    assert not step.reachable and re.fullmatch(r"pre-grasp: panda_link\d hits wall", step.reason)
    assert planned.executable is False
    assert any("target" in w and "hits wall" in w for w in planned.warnings)
    # The grasp planner's next candidate (from above) clears the wall, and the plan takes it.
    task, planned = build_task(plan, assembly, layout(), default_robot(),
                               grasps=lambda step, in_place: [SIDE, TOP])
    assert task.executable and planned.executable
    assert planned.step("target").grasp == TOP


def test_a_part_taken_from_below_the_fixture_says_so():
    # The post slides off sideways, held from underneath: the hand would come up through the
    # fixture's top it stands on. (Leaving downwards, it would go into the fixture itself:
    # tests/cell/test_until_clear.py.)
    assembly, plan = wall_scene(TOP)
    below = grasp([0.0, 0.0, 0.0], [0, 0, 1], [0, 1, 0])
    plan = replace(plan, steps=(replace(plan.steps[0], direction=(1, 0, 0), grasp=below), plan.steps[1]))
    task, planned = build_task(plan, assembly, layout(), default_robot())
    step = next(s for s in task.steps if s.part == "target")
    assert not step.reachable and step.reason.endswith(
        "(taken from below: its pre-grasp lies 30 mm under the top of the fixture the assembly stands on)")
    assert planned.executable is False
    # Held from below higher up, its TCP clears the fixture but the hand's flange would sit
    # under the floor: 40 - 30 (standoff) - 103.4 (the Franka Hand's TCP to flange).
    higher = grasp([0.0, 0.0, 40.0], [0, 0, 1], [0, 1, 0])
    plan = replace(plan, steps=(replace(plan.steps[0], grasp=higher), plan.steps[1]))
    step = next(s for s in build_task(plan, assembly, layout(), default_robot())[0].steps if s.part == "target")
    assert not step.reachable and step.reason.endswith(
        "(taken from below: its flange at the pre-grasp would be 93 mm under the floor the arm stands on)")
    # From above, the same post is no such case.
    assert "from below" not in " ".join(s.reason for s in build_task(wall_scene(TOP)[1], assembly, layout(),
                                                                          default_robot())[0].steps)


def _assert_out_of_reach_by_over_a_metre(assembly, plan, far):
    task, planned = build_task(plan, assembly, far, default_robot())
    step = next(s for s in task.steps if s.part == "target")
    match = re.fullmatch(r"pre-grasp: out of reach by (\d+) mm", step.reason)
    assert not step.reachable and match
    # The Panda reaches about 0.85 m: from 2 m away, more than a metre is missing.
    assert 1000 < int(match.group(1)) < 1700
    assert not task.executable and planned.executable is False
    return task


def test_an_arm_two_metres_away_says_by_how_much():
    assembly, plan = wall_scene(TOP)
    task = _assert_out_of_reach_by_over_a_metre(assembly, plan, layout(base=(-2000.0, 0.0, 0.0)))
    assert task.steps[0].reachable  # the wall is the fixture's


def test_plans_without_grasps_or_incomplete_are_refused():
    assembly, plan = wall_scene(TOP)
    with pytest.raises(InputError, match="no grasps"):
        build_task(replace(plan, executable=None), assembly, layout(), default_robot())
    with pytest.raises(InputError, match="in place"):
        build_task(replace(plan, success=False), assembly, layout(), default_robot())


def test_feeders_do_not_overlap_and_must_fit():
    assembly = Assembly("two", (box("a", [-10, -10, 0], [10, 10, 20]), box("b", [-30, -5, 20], [30, 5, 25])))
    steps = [Step(0, "a", 0, "free", (0, 0, 1), 1.0), Step(1, "b", 0, "free", (0, 0, 1), 1.0)]
    poses = feeder_poses(assembly, steps, layout(), 1.0)
    boxes = [assembly.part(p).vertices @ poses[p][:3, :3].T + poses[p][:3, 3] for p in ("a", "b")]
    (a0, a1), (b0, b1) = [(b.min(axis=0), b.max(axis=0)) for b in boxes]
    assert a1[0] <= b0[0] or b1[0] <= a0[0] or a1[1] <= b0[1] or b1[1] <= a0[1]
    assert a0[2] == pytest.approx(1.0)  # 1 mm above the table's top at z = 0
    # A part grasped from its side is turned so the hand comes down onto it.
    side = [replace(steps[1], grasp=grasp([0.0, 0.0, 22.5], [1, 0, 0], [0, 1, 0], width=10.0))]
    turned = feeder_poses(assembly, side, layout(), 1.0)["b"]
    assert turned[:3, :3] @ np.array([1.0, 0.0, 0.0]) == pytest.approx([0.0, 0.0, -1.0])
    small = replace(layout(), putdown=replace(layout().putdown, size=(100.0, 100.0, 20.0)))
    with pytest.raises(ConfigError, match="do not fit"):
        feeder_poses(assembly, steps * 5, small, 1.0)


def test_a_step_a_later_part_gets_in_the_way_of_is_postponed():
    assembly, plan = wall_scene(SIDE)
    # The wall is no fixture here: it comes out second, lifted by a grasp on its top edge.
    wall = grasp([-245.0, -150.0, 120.0], [0, 0, -1], [1, 0, 0], width=30.0)
    plan = replace(plan, fixture=None, steps=(plan.steps[0], replace(plan.steps[1], grasp=wall)))
    roomy = replace(layout(), putdown=replace(layout().putdown, size=(300.0, 480.0, 20.0)))  # the wall is 400 long
    task, planned = build_task(plan, assembly, roomy, default_robot(), order="disassembly")
    # From the side the arm reaches the cube only once the wall is gone: the wall goes first.
    assert [s.part for s in planned.steps] == ["wall", "target"]
    assert task.executable and planned.executable
    assert [s.part for s in task.steps] == ["wall", "target"]


def test_a_thin_part_rests_high_enough_for_the_pads_to_clear_the_table():
    # A rod 6 mm thick grasped from above at its middle: the 20 mm pads reach 10 mm down past
    # the TCP, 7 mm below the rod's bottom. Laid on the table as it is, the pads would go in.
    hand = ParallelGripper()
    rod = grasp([0.0, 0.0, 3.0], [0, 0, -1], [0, 1, 0], width=6.0)
    assembly = Assembly("rod", (box("rod", [-40, -3, 0], [40, 3, 6]), box("cube", [50, -10, 0], [70, 10, 20])))
    steps = [Step(0, "rod", 0, "free", (0, 0, 1), 6.0, tool="gripper", grasp=rod),
             Step(1, "cube", 0, "free", (0, 0, 1), 20.0, tool="gripper",
                  grasp=grasp([60.0, 0.0, 10.0], [0, 0, -1], [0, 1, 0], width=20.0))]
    top = layout().putdown.position[2]

    def lowest_pad(poses):
        pose = poses["rod"] @ rod.pose
        return min(b.corners(pose)[:, 2].min() for b in hand.boxes(hand.open_width(rod.width)))

    bare = feeder_poses(assembly, steps, layout(), 1.0)
    assert lowest_pad(bare) < top  # the check that fails without the hand
    poses = feeder_poses(assembly, steps, layout(), 1.0, hands=(hand,))
    assert lowest_pad(poses) == pytest.approx(top + 1.0)
    # The slots hold the pads too: the cube lies a gap beyond the rod's opened pads.
    pads = np.vstack([b.corners(poses["rod"] @ rod.pose) for b in hand.boxes(hand.open_width(rod.width))
                      if b.name.startswith("pad")])
    cube = assembly.part("cube").vertices @ poses["cube"][:3, :3].T + poses["cube"][:3, 3]
    rod_at = assembly.part("rod").vertices @ poses["rod"][:3, :3].T + poses["rod"][:3, 3]
    lo, hi = np.minimum(pads.min(axis=0), rod_at.min(axis=0)), np.maximum(pads.max(axis=0), rod_at.max(axis=0))
    c_lo, c_hi = cube.min(axis=0), cube.max(axis=0)
    apart = max(c_lo[0] - hi[0], lo[0] - c_hi[0], c_lo[1] - hi[1], lo[1] - c_hi[1])
    assert apart >= layout().gap - 1e-9


def _crowded_scene(after=()):
    """The post beside a 20 mm block, the wall the fixture; the post comes out first, and no
    grasp of it is clear while the block stands beside it (the grasp source says so)."""
    assembly, plan = wall_scene(TOP)
    block = box("block", [15, -10, 0], [35, 10, 40])
    assembly = Assembly("crowded", assembly.parts + (block,))
    lift = grasp([25.0, 0.0, 30.0], [0, 0, -1], [0, -1, 0], width=20.0)
    target, wall = plan.steps
    steps = (replace(target, grasp=None, grasp_reason="no grasp: fingers hit block"),
             Step(1, "block", 0, "free", (0, 0, 1), 40.0, tool="gripper", grasp=lift, after=after),
             replace(wall, index=2))
    plan = replace(plan, assembly_name="crowded", parts=("target", "block", "wall"), steps=steps)

    def source(step, in_place):
        if step.part == "target":
            return [] if "block" in in_place else [TOP]
        return [lift] if step.part == "block" else []

    return assembly, plan, source


def test_a_step_no_grasp_reaches_in_its_state_is_moved_after_its_neighbour():
    assembly, plan, source = _crowded_scene()
    roomy = replace(layout(), putdown=replace(layout().putdown, size=(300.0, 300.0, 20.0)))
    task, planned = build_task(plan, assembly, roomy, default_robot(), grasps=source, order="disassembly")
    # With the block in place no grasp holds the post; once the block is gone, one does.
    assert [s.part for s in planned.steps] == ["block", "target", "wall"]
    assert task.executable and planned.executable
    assert planned.step("target").grasp == TOP
    # Where the precedences keep the block until the post is out, the post stays unreachable.
    assembly, plan, source = _crowded_scene(after=("target",))
    task, planned = build_task(plan, assembly, roomy, default_robot(), grasps=source, order="disassembly")
    assert [s.part for s in planned.steps] == ["target", "block", "wall"]
    step = next(s for s in task.steps if s.part == "target")
    assert not step.reachable and step.reason.startswith("no grasp")
    assert planned.executable is False


def test_the_shipped_cell_two_metres_off_says_by_how_much():
    # The shipped cell (frame "bounds") with its arm standing 2 m from the bounds' centre.
    from glare.cell.layout import default_layout

    assembly, plan = wall_scene(TOP)
    half_depth = (assembly.bounds[1, 0] - assembly.bounds[0, 0]) / 2
    _assert_out_of_reach_by_over_a_metre(assembly, plan, replace(default_layout(), arm_standoff=2000.0 - half_depth))


def test_grasps_whose_hand_dips_into_the_fixture_spend_no_tries():
    """A hand whose lower pad goes into the fixture the post stands on meets it in any arm
    configuration: two dozen such grasps (the step's own first) are passed over, and the
    grasp from above, offered last, is the one the task uses."""
    from glare.cell import task as task_module

    assembly, plan = wall_scene(TOP)
    # Jaws closing along z round the post's foot: the lower pad lies 5 to 13 mm below its base.
    low = [grasp([0.0, y, 5.0], [1, 0, 0], [0, 0, 1]) for y in np.linspace(-4.0, 4.0, task_module._MAX_OTHER_GRASPS + 1)]
    target, wall = plan.steps
    plan = replace(plan, steps=(replace(target, grasp=low[0]), wall))

    def source(step, in_place):
        return low[1:] + [TOP] if step.part == "target" else []

    task, planned = build_task(plan, assembly, layout(), default_robot(), grasps=source)
    assert task.executable
    assert planned.step("target").grasp == TOP
    # Offered only the grasps into the fixture, they are tried (one must say why) and fail.
    task, planned = build_task(plan, assembly, layout(), default_robot(), grasps=lambda step, in_place: low[1:])
    assert not next(s for s in task.steps if s.part == "target").reachable


def _blocks(n: int) -> tuple[Assembly, list[Step]]:
    """`n` 40 x 30 x 20 mm blocks stacked on the fixture, each lifted off from above."""
    parts = tuple(box(f"p{k:02d}", [-20, -15, 20 * k], [20, 15, 20 * k + 20]) for k in range(n))
    steps = [Step(n - 1 - k, f"p{k:02d}", 0, "free", (0, 0, 1), 20.0, tool="gripper",
                  grasp=grasp([0.0, 0.0, 20 * k + 10.0], [0, 0, -1], [0, 1, 0], width=30.0))
             for k in reversed(range(n))]
    return Assembly("blocks", parts), steps


def _table_box(slab):
    half = np.asarray(slab.size[:2]) / 2
    return np.asarray(slab.position[:2]) - half, np.asarray(slab.position[:2]) + half


def test_a_table_too_small_grows_away_from_the_assembly_and_holds_every_part():
    # 40 blocks with the Franka Hand's fingers beside each (76 x 44 mm slots): the 300 x 200 mm
    # table holds 6 rows of 3 at most. Asked to, it grows; its edges towards the assembly stay.
    assembly, steps = _blocks(40)
    hands = (ParallelGripper(),)
    with pytest.raises(ConfigError, match=r"do not fit the put-down table \(300 x 200 mm\).*enlarge \[putdown\]"):
        put_down_layout(assembly, steps, layout(), 1.0, hands)
    seen = []
    slots, table = put_down_layout(assembly, steps, layout(), 1.0, hands,
                                   reaches=lambda step, pose: seen.append(step.part) or True)
    written_lo, written_hi = _table_box(layout().putdown)
    lo, hi = _table_box(table)
    assert table.size[0] > 300.0 and table.size[1] >= 200.0 and table.size[2] == 20.0
    assert hi[0] == pytest.approx(written_hi[0]) and lo[1] == pytest.approx(written_lo[1])  # towards the assembly
    assert table.position[2] == layout().putdown.position[2]
    assert sorted(slots) == [s.part for s in sorted(steps, key=lambda s: s.part)]
    boxes = [(s_lo, s_hi) for _, s_lo, s_hi in slots.values()]
    for s_lo, s_hi in boxes:  # on the grown table's top, a gap in from its edges
        assert np.all(s_lo[:2] >= lo + layout().gap - 1e-9) and np.all(s_hi[:2] <= hi - layout().gap + 1e-9)
    for i, (a_lo, a_hi) in enumerate(boxes):
        for b_lo, b_hi in boxes[i + 1:]:
            apart = max(b_lo[0] - a_hi[0], a_lo[0] - b_hi[0], b_lo[1] - a_hi[1], a_lo[1] - b_hi[1])
            assert apart >= layout().gap - 1e-9
    for name, (pose, _, _) in slots.items():  # the parts themselves lie `drop` above the top
        v = assembly.part(name).vertices @ pose[:3, :3].T + pose[:3, 3]
        assert v[:, 2].min() == pytest.approx(1.0)
    # Only the slots beyond the written table are asked about the arm's reach.
    beyond = {p for p, (_, s_lo, s_hi) in slots.items()
              if np.any(s_lo[:2] < written_lo - 1e-9) or np.any(s_hi[:2] > written_hi + 1e-9)}
    assert beyond and set(seen) == beyond


def test_a_grown_table_the_arm_cannot_reach_is_refused_saying_what_to_change():
    assembly, steps = _blocks(40)
    with pytest.raises(ConfigError, match=r"the arm does not reach p\d\d's place .*move \[putdown\] position nearer"):
        put_down_layout(assembly, steps, layout(), 1.0, (ParallelGripper(),), reaches=lambda step, pose: False)


def test_what_fits_the_written_table_lies_as_it_always_has():
    # Rows along x from the table's -x, -y corner, the deepest first; the table is the written one.
    assembly = Assembly("two", (box("a", [-10, -10, 0], [10, 10, 20]), box("b", [-30, -5, 20], [30, 5, 25])))
    steps = [Step(0, "a", 0, "free", (0, 0, 1), 1.0), Step(1, "b", 0, "free", (0, 0, 1), 1.0)]
    slots, table = put_down_layout(assembly, steps, layout(), 1.0, reaches=lambda step, pose: False)
    assert table == layout().putdown
    lo, _ = _table_box(table)
    gap = layout().gap
    assert slots["a"][1][:2] == pytest.approx(lo + gap)                        # the deeper one first
    assert slots["b"][1][:2] == pytest.approx([lo[0] + gap + 20 + gap, lo[1] + gap])


def test_the_task_grows_the_table_within_the_arms_reach_and_says_so():
    from glare.cell.task import _Builder
    from glare.model.plan import Plan

    assembly, steps = _blocks(16)  # 10 fit the written table
    plan = Plan("blocks", "", assembly.names, True, steps=tuple(steps), hands=(ParallelGripper(),), executable=True)
    builder = _Builder(plan, assembly, layout(), default_robot(), TaskOptions())
    table = builder.layout.putdown
    assert table.size[0] * table.size[1] > 300.0 * 200.0
    assert builder.notes == [f"cell: the put-down table grows from 300 x 200 to {table.size[0]:.0f} x "
                             f"{table.size[1]:.0f} mm, away from the assembly, to hold the 16 steps' parts"]
    # The arm's links meet the grown table: its obstacle reaches past the written -x edge.
    edge = table.position[0] - table.size[0] / 2
    assert edge < -400.0 and builder.table.bounds[0][0] * 1000 == pytest.approx(edge)
    for step in steps:  # every slot, on the table or beyond where it was written, in reach
        assert builder._reaches_slot(step, builder.feeders[step.part])
