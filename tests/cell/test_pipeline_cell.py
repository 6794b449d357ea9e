"""pipeline.run with a cell, and glare plan --cell: the arm's check and the task come last."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

pytest.importorskip("pinocchio")
pytest.importorskip("toppra")

from glare.cell.layout import default_layout  # noqa: E402
from glare.cli import main  # noqa: E402
from glare.model.hand import ParallelGripper  # noqa: E402
from glare.pipeline import RunOptions, run  # noqa: E402
from glare.planning import plan as glare_plan  # noqa: E402

from .conftest import grasp  # noqa: E402


def _with_top_grasps(assembly, relations, seed=0):
    """glare's plan with each part held from above across y (a stand-in for grasp planning)."""
    planned = glare_plan(assembly, relations, seed=seed)
    steps = []
    for step in planned.steps:
        lo, hi = assembly.part(step.part).bounds
        steps.append(replace(step, tool="gripper",
                             grasp=grasp((lo + hi) / 2, [0, 0, -1], [0, -1, 0], width=float(hi[1] - lo[1]))))
    return replace(planned, steps=tuple(steps), hands=(ParallelGripper(),), executable=True)


def test_run_with_a_cell_builds_the_assembly_task():
    result = run("example:stack", RunOptions(cell=default_layout(), validate=False), planner=_with_top_grasps)
    task = result.task
    assert task is not None and task.executable and result.final.executable
    assert task.order.value == "assembly" and [s.part for s in task.steps] == ["bottom", "middle", "top"]
    assert task.steps[0].reason == "held by the fixture" and not task.steps[0].segments
    assert task.table_estimate_s > 0 and task.robot_time_s > 0
    assert {"task_s", "reach_s", "transfer_s", "timing_s"} <= set(result.timings)
    # Parts wait on the table apart from one another, above its top face.
    top = default_layout().placed(result.assembly.bounds, "mm").putdown.position[2]
    boxes = []
    for s in task.steps[1:]:
        on_table = result.assembly.part(s.part).vertices @ s.feeder[:3, :3].T + s.feeder[:3, 3]
        boxes.append(np.array([on_table.min(axis=0), on_table.max(axis=0)]))
    assert all(b[0, 2] > top for b in boxes)
    assert boxes[0][1, 0] <= boxes[1][0, 0] or boxes[1][1, 0] <= boxes[0][0, 0]


@pytest.mark.parametrize("argv, match", [
    (["--task", "t.json"], "need --cell"),
    (["--disassembly"], "need --cell"),
])
def test_cell_options_need_a_cell(argv, match, capsys):
    assert main(["plan", "example:stack", *argv]) == 2
    assert match in capsys.readouterr().err


def test_cell_and_robot_are_one_file(tmp_path, capsys):
    from importlib import resources

    cell = resources.files("glare").joinpath("optimization", "robot.toml")
    assert main(["plan", "example:stack", "--cell", str(cell), "--robot", str(cell), "-o",
                 str(tmp_path / "p.json")]) == 2
    assert "not both" in capsys.readouterr().err


def test_with_a_cell_up_is_the_cells_vertical_not_auto(tmp_path, capsys):
    from importlib import resources

    from glare.io.plan_json import read_plan

    cell = resources.files("glare").joinpath("optimization", "robot.toml")
    out = tmp_path / "p.json"
    main(["plan", "example:stack", "--cell", str(cell), "-o", str(out)])
    assert "up is the cell's +z" in capsys.readouterr().err
    assert read_plan(out).up == (0.0, 0.0, 1.0)
