"""The side of the assembly the arm stands on: the one from which it does the most steps."""

from __future__ import annotations

import re
from dataclasses import replace

import pytest

pytest.importorskip("pinocchio")
pytest.importorskip("toppra")

from glare.cell.layout import default_layout  # noqa: E402
from glare.cell.placement import build_task_on_best_side, placements, reach_score  # noqa: E402
from glare.model.assembly import Assembly  # noqa: E402
from glare.model.hand import ParallelGripper  # noqa: E402
from glare.model.plan import Plan, Step  # noqa: E402
from glare.optimization import default_robot  # noqa: E402

from .conftest import box, grasp  # noqa: E402


def _far_post() -> tuple[Assembly, Plan]:
    """A 700 mm deep, 900 mm wide base (the fixture's part) and a post at its +x end, held from its +x face
    (the hand comes in towards -x), lifted off."""
    assembly = Assembly("far post", (box("base", [-350, -450, 0], [350, 450, 20]),
                                     box("post", [250, -10, 20], [270, 10, 120])))
    held = grasp([270.0, 0.0, 90.0], [-1, 0, 0], [0, 1, 0])
    plan = Plan("far post", "", ("post", "base"), True, steps=(
        Step(0, "post", 0, "free", (0, 0, 1), 30.0, tool="gripper", grasp=held),
        Step(1, "base", 0, "free", (0, 0, 1), 20.0, tool="gripper")),
        fixture="base", hands=(ParallelGripper(),), executable=True)
    return assembly, plan


def test_a_step_only_the_far_side_reaches_turns_the_cell():
    assembly, plan = _far_post()
    robot = default_robot()
    written = replace(default_layout(), long_side=False)
    # From -x the hand points back at the arm from 0.9 m away, from -y and +y it comes in
    # sideways 0.75 m out (both out of the Panda's reach); from +x it points away from the
    # arm 0.4 m out.
    assert reach_score(written, plan, assembly, robot) == 0
    assert [reach_score(side, plan, assembly, robot) for side in written.sides()] == [0, 0, 1, 0]
    fixed, fixed_plan = build_task_on_best_side(plan, assembly, replace(written, choose_side=False), robot)
    assert not fixed.executable and fixed_plan.executable is False
    assert "out of reach" in next(s for s in fixed.steps if s.part == "post").reason
    timings: dict = {}
    task, planned = build_task_on_best_side(plan, assembly, written, robot, timings=timings)
    assert task.executable and planned.executable
    assert task.base[0, 3] > 350.0 and task.base[0, 0] == pytest.approx(-1.0)  # beyond +x, facing -x
    assert any("the +x side" in w and "on the -x side" in w for w in planned.warnings)
    assert timings["side_s"] > 0


def test_an_executable_task_keeps_the_written_side():
    far, plan = _far_post()
    # The post near the base's -x end, held from its -x face: the arm's side.
    assembly = Assembly("near post", (far.part("base"), box("post", [-150, -10, 20], [-130, 10, 220])))
    near = grasp([-150.0, 0.0, 180.0], [1, 0, 0], [0, 1, 0])
    plan = replace(plan, steps=(replace(plan.steps[0], grasp=near), plan.steps[1]))
    timings: dict = {}
    task, planned = build_task_on_best_side(plan, assembly, replace(default_layout(), long_side=False), default_robot(),
                                            timings=timings)
    assert task.executable and "side_s" not in timings
    assert task.base[0, 3] < -350.0 and not any("side of the assembly" in w for w in planned.warnings)


def test_a_step_no_side_reaches_at_the_written_standoff_moves_the_arm_nearer_or_farther():
    # A post on the near face of a 900 mm wide base, held 250 mm up from the arm's side with
    # the hand pointing away from it: at 300 mm the flange would be 200 mm in front of the
    # base at shoulder height, where the Panda's wrist folds into its own base, and from the
    # other three sides it is too far (across the base or pointing back at the arm).
    assembly = Assembly("near post", (box("base", [-100, -450, 0], [100, 450, 20]),
                                      box("post", [-100, -10, 20], [-80, 10, 290])))
    held = grasp([-90.0, 0.0, 250.0], [1, 0, 0], [0, 1, 0])
    plan = Plan("near post", "", ("post", "base"), True, steps=(
        Step(0, "post", 0, "free", (0, 0, 1), 30.0, tool="gripper", grasp=held),
        Step(1, "base", 0, "free", (0, 0, 1), 20.0, tool="gripper")),
        fixture="base", hands=(ParallelGripper(),), executable=True)
    robot = default_robot()
    written = replace(default_layout(), long_side=False)
    tried = placements(written)
    assert tried[:4] == written.sides() and len(tried) == 12
    assert sorted({p.arm_standoff for p in tried}) == pytest.approx([200.0, 300.0, 400.0])
    scores = [reach_score(p, plan, assembly, robot) for p in tried]
    assert scores[:4] == [0, 0, 0, 0] and max(scores) == 1
    task, planned = build_task_on_best_side(plan, assembly, written, robot)
    assert task.executable and planned.executable
    note = next(w for w in planned.warnings if w.startswith("cell: the arm stands on"))
    # Both steps (the base's held by the fixture) there; as written, only the base's.
    assert re.fullmatch(r"cell: the arm stands on the [+-][xy] side of the assembly, (200|400) mm from it, where it "
                        r"does 2 of 2 steps; on the -x side, 300 mm from it, as the cell file writes it, 1", note)
