"""glare simulate: a MuJoCo replay of a robot program that fails what passes through a part."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import trimesh

pytest.importorskip("pinocchio")
pytest.importorskip("toppra")
pytest.importorskip("mujoco._specs")

from glare.cell.arm import Arm  # noqa: E402
from glare.cli import main  # noqa: E402
from glare.io.task_json import write_task  # noqa: E402
from glare.model.assembly import Assembly  # noqa: E402
from glare.verify.physics import replay  # noqa: E402

from .conftest import box, layout  # noqa: E402


@pytest.fixture(scope="module")
def scene(top_task):
    assembly, _, task, _ = top_task
    return assembly, task


def test_a_planned_task_replays_clean(scene):
    assembly, task = scene
    report = replay(assembly, task, keep_frames=5)
    assert report.ok, report.summary_lines()
    assert report.checked > 50 and len(report.frames) == 5
    # The target ends at its assembled pose.
    assert np.allclose(report.frames[-1].poses["target"], np.eye(4), atol=0.05)  # mm: IK leaves microns


def test_an_arm_passing_through_a_part_fails(scene):
    assembly, task = scene
    # A block where the elbow is at the ready pose, where every transfer starts and ends.
    arm = Arm(layout().arm, "mm")
    elbow = dict(arm.link_poses(arm.home))["panda_link4"][:3, 3]
    blocked = Assembly("blocked", assembly.parts + (box("block", elbow - 30, elbow + 30),))
    report = replay(blocked, task, keep_frames=0)
    assert not report.ok
    assert any(t.part == "block" and t.mover.startswith("panda_link") and t.depth > 1.0 for t in report.touches)
    assert any("into block" in line for line in report.summary_lines())


def test_a_hand_closing_beside_its_part_fails(scene):
    assembly, task = scene
    # The target waits 50 mm away from the feeder pose the program picks it at.
    away = np.eye(4)
    away[0, 3] = 50.0
    moved = tuple(replace(s, feeder=away @ s.feeder) if s.part == "target" else s for s in task.steps)
    report = replay(assembly, replace(task, steps=moved), keep_frames=0)
    assert not report.ok
    assert any("closes" in p and "beside target" in p for p in report.problems)


def test_glare_simulate_exit_codes(scene, tmp_path):
    assembly, task = scene
    folder = tmp_path / "wall"
    folder.mkdir()
    for part in assembly.parts:
        trimesh.Trimesh(part.vertices, part.triangles).export(folder / f"{part.name}.stl")
    path = write_task(task, tmp_path / "wall.task.json")
    assert main(["simulate", str(folder), str(path)]) == 0
    assert (tmp_path / "wall.task.gif").stat().st_size > 1000
    trimesh.creation.box(bounds=[[-80, -40, 0], [-40, 40, 400]]).export(folder / "post.stl")
    assert main(["simulate", str(folder), str(path), "--no-gif"]) == 1


def test_the_plan_report_shows_the_replay(top_task, tmp_path):
    from glare.report.plan_report import write_plan_report

    assembly, plan, task, _ = top_task
    index = write_plan_report(assembly, plan, tmp_path, width=160, height=120, task=task)
    assert (tmp_path / "replay.gif").stat().st_size > 0
    assert "replay.gif" in index.read_text()
